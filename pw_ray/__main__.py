"""``python -m pw_ray``: the same as the ``pw-ray`` command."""

import sys

from pw_ray.cli import main

sys.exit(main())
