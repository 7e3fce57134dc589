"""Input and output: scenario files (TOML) and the command line's output folders."""
