"""Root pytest configuration, loaded for unit tests and notebooks alike.

Set before any notebook kernel starts (nbval kernels inherit this environment): every
notebook runs its CI-sized lesson (``AGBOT_FAST=1``) and draws static figures instead of
live widgets.  Export ``AGBOT_FAST=0`` to test the full lessons.
"""

import os

os.environ.setdefault("AGBOT_FAST", "1")
os.environ.setdefault("AGBOT_STATIC_WIDGETS", "1")
