"""Command-line tools of chatter_monitor."""
