"""What the commands share: options.py (one-line parser errors, option validators, exit statuses),
output.py (files written atomically, output folders staged and swapped in whole), progress.py (the
progress bar) and extras.py (the one line that names a missing optional dependency)."""
