"""One module per `semgrasp` subcommand; each defines `configure(parser)` and `run(args)`."""
