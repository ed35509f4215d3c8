"""Monte Carlo campaigns over swarm_sim scenarios (issue 14): expand, run, aggregate, report.

Entry point: tools/swarm_campaign.py. Format and usage: docs/CAMPAIGN.md.
Modules: distributions (what varies, sampled by hash streams), spec (the campaign file),
geometry (the paper's family of scenes), scenario_toml (writing scenario files), plan
(expansion into runs), simulator (the only coupling to swarm_sim), results (per-run records,
resume), engines (local, Slurm), stats (Wilson, McNemar), report (Markdown, PNG, HTML).
"""

TOOL_VERSION = "1"
