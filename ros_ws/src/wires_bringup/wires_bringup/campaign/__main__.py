import sys

from wires_bringup.campaign.cli import main

sys.exit(main())
