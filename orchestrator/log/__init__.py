"""The run's MCAP log and every file a command writes: the records and their schemas, reading a log
back and salvaging a damaged one (runlog); writing under a lock to a temporary name, renamed into
place only once complete (outputs).

May import: controllers.description.
"""
