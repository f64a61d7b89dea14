"""The process a run lives in: its signals (interrupts: Ctrl-C, SIGTERM, SIGHUP, SIGQUIT counted from
the first line, then an orderly stop) and what its loop is doing (activity: the FMU call in progress and
the tick's time, in shared memory that the supervisor reads even while the loop is stuck or dead), and
its lifetime (lifetime: a child that dies with its parent).

May import: nothing.
"""
