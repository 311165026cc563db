"""``python -m tpv_sym``: the ``tpv-sym`` command line."""
import sys

from .cli import main

sys.exit(main())
