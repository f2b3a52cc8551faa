<?xml version="1.0" encoding="UTF-8" ?>
<!--
  Fast DDS settings of a `slung run` (its processes take this file through
  FASTRTPS_DEFAULT_PROFILES_FILE unless that variable is set already).

  A reliable writer learns that its samples arrived only from the ACKNACK a reader sends in
  answer to a heartbeat, and Fast DDS sends one every 3 s by default: the end of a run, which
  waits until every sample is acknowledged before the next process is stopped, waited 1.5 s on
  average for nothing. 50 ms heartbeats cost a few hundred small packets a second on localhost.
-->
<profiles xmlns="http://www.eprosima.com/XMLSchemas/fastRTPS_Profiles">
  <data_writer profile_name="slung_writer" is_default_profile="true">
    <times>
      <heartbeatPeriod>
        <sec>0</sec>
        <nanosec>50000000</nanosec>
      </heartbeatPeriod>
    </times>
  </data_writer>
</profiles>
