"""`wing-sim`, the offline command line: one module per subcommand (`add_arguments(parser)`, `run(args) -> int`)."""
