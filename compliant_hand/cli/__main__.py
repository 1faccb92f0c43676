"""``python -m compliant_hand.cli`` = ``compliant-hand``."""

import sys

from compliant_hand.cli import main

sys.exit(main())
