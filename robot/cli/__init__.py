"""The robot package's `silsim` subcommands (rcm-check, bench sim)."""
