import sys

from fss_sat.cli import main

sys.exit(main())
