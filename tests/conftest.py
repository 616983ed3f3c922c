"""Suite-wide set-up: the signal tests need Ctrl-C to mean what it means in a terminal.

A shell starts a background job (``make test &``, ``nohup``, some CI runners) with SIGINT ignored, and an ignored
signal stays ignored across exec: the pytest process and every ``vsadmit`` it starts would then never see the
Ctrl-C a test sends (``signal.pause()`` waits forever, a child runs to its end).  The suite restores Python's
default handler once, before any test, so its processes start as they would from a terminal.
"""

import signal

if signal.getsignal(signal.SIGINT) is signal.SIG_IGN:
    signal.signal(signal.SIGINT, signal.default_int_handler)
