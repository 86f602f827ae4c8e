import sys

from mesolab.cli import main

sys.exit(main())
