"""The one exit-code rule of every ``vsadmit`` command (README "Exit codes")."""

#: The one exit-code rule of every command.
EXIT_OK, EXIT_RUN_FAILED, EXIT_BAD_INPUT, EXIT_INTERRUPTED = 0, 1, 2, 130
EXIT_CODES = {
    EXIT_OK: "done",
    EXIT_RUN_FAILED: "a run failed (its folder is kept and says why)",
    EXIT_BAD_INPUT: "bad input or environment (one line naming the thing); nothing was run",
    EXIT_INTERRUPTED: "interrupted (Ctrl-C or SIGTERM); what was computed is kept",
}
