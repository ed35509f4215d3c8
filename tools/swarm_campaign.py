#!/usr/bin/python3
"""Monte Carlo campaigns over swarm_sim (issue 14). Usage: docs/CAMPAIGN.md, or --help.

    tools/swarm_campaign.py run tools/campaigns/paper_family.toml          # all cores
    tools/swarm_campaign.py run CAMPAIGN.toml --engine slurm               # a Slurm job array
    tools/swarm_campaign.py report out/campaigns/NAME                      # aggregate again
    tools/swarm_campaign.py rerun CAMPAIGN.toml s00042-r0-dfrpsr           # reproduce one run

Runs with Debian's /usr/bin/python3 (3.11: tomllib; matplotlib for the figures).
"""

import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from campaign.cli import main  # noqa: E402

if __name__ == "__main__":
    sys.exit(main())
