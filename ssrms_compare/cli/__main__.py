"""``python -m ssrms_compare.cli``: the ``ssrms-compare`` command."""

import sys

from ssrms_compare.cli import main

sys.exit(main())
