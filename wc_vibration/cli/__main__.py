"""``python -m wc_vibration.cli``."""

from . import console_main

console_main()
