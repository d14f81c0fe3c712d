# The command-line client arrives with its own issue.
