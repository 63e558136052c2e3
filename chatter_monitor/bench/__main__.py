"""``python -m chatter_monitor.bench`` (what ``make bench`` runs)."""

from chatter_monitor.bench.runner import main

raise SystemExit(main())
