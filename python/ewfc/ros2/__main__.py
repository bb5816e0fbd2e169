"""``python -m ewfc.ros2 run|fake|record|plot ...``, the same as ``ewfc ros ...``."""

import sys

from ewfc.ros2.cli import main

sys.exit(main())
