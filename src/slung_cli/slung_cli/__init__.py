"""The slung command line: parses arguments, calls the packages doing the work."""
