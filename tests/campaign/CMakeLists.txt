# tests/campaign: the Monte Carlo campaign tool (tools/swarm_campaign.py, docs/CAMPAIGN.md).
# The tool runs with Debian's /usr/bin/python3 (tomllib, matplotlib; scipy for the oracles).
find_program(SWARM_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
set(_campaign_dir ${CMAKE_CURRENT_SOURCE_DIR})

# Distributions, campaign file errors, TOML writer, the gap generator measured by brute force,
# Wilson / McNemar / quantiles against scipy, numpy and published values; no simulator.
add_test(NAME campaign.unit
         COMMAND ${SWARM_SYSTEM_PYTHON} ${_campaign_dir}/campaign_unit_test.py
                 --root ${PROJECT_SOURCE_DIR})
set_tests_properties(campaign.unit PROPERTIES LABELS unit)

# swarm_sim accepts every scenario the generator writes over wide ranges of every parameter.
add_test(NAME campaign.scenes_valid
         COMMAND ${SWARM_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/swarm_campaign.py expand
                 ${_campaign_dir}/data/wide.toml --out ${CMAKE_CURRENT_BINARY_DIR}/wide --force
                 --check --sim $<TARGET_FILE:swarm_sim>)
set_tests_properties(campaign.scenes_valid PROPERTIES LABELS campaign
                     PASS_REGULAR_EXPRESSION "swarm_sim accepts 100 of 100")

# The local engine: -j 1 and -j 2 give the same bytes, resume after lost results and after
# SIGINT, rerun reproduces a run's CAN log, exit statuses. Leaves the reference for Slurm.
add_test(NAME campaign.local_engine
         COMMAND ${SWARM_SYSTEM_PYTHON} ${_campaign_dir}/campaign_engine_test.py
                 --root ${PROJECT_SOURCE_DIR} --sim $<TARGET_FILE:swarm_sim>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/engines)
set_tests_properties(campaign.local_engine PROPERTIES LABELS campaign
                     FIXTURES_SETUP campaign_local_reference)

# The Slurm engine on a one-node cluster it starts and stops (munged, slurmctld, slurmd as
# root): the same bytes as the local engine, and a resume through Slurm.
add_test(NAME campaign.slurm_engine
         COMMAND ${SWARM_SYSTEM_PYTHON} ${_campaign_dir}/campaign_slurm_test.py
                 --root ${PROJECT_SOURCE_DIR} --sim $<TARGET_FILE:swarm_sim>
                 --reference ${CMAKE_CURRENT_BINARY_DIR}/engines/j1
                 --work ${CMAKE_CURRENT_BINARY_DIR}/slurm)
set_tests_properties(campaign.slurm_engine PROPERTIES LABELS campaign
                     FIXTURES_REQUIRED campaign_local_reference SKIP_RETURN_CODE 77
                     TIMEOUT 300)

# swarm_sim accepts the fault mix the shipped fault campaign draws (scenarios/README.md,
# "Faults"): random loss, a follower lost, the leader lost.
add_test(NAME campaign.fault_scenes_valid
         COMMAND ${SWARM_SYSTEM_PYTHON} ${PROJECT_SOURCE_DIR}/tools/swarm_campaign.py expand
                 ${PROJECT_SOURCE_DIR}/tools/campaigns/faults.toml
                 --out ${CMAKE_CURRENT_BINARY_DIR}/faults --force --limit 30
                 --check --sim $<TARGET_FILE:swarm_sim>)
set_tests_properties(campaign.fault_scenes_valid PROPERTIES LABELS campaign
                     PASS_REGULAR_EXPRESSION "swarm_sim accepts 60 of 60")

# tools/rerun_scenes.py (a list of a campaign's scenes reflown and tallied): two scenes of
# data/small.toml, the tally against a results.csv, its exit statuses on bad input.
add_test(NAME campaign.rerun_scenes
         COMMAND ${SWARM_SYSTEM_PYTHON} ${_campaign_dir}/rerun_scenes_test.py
                 --root ${PROJECT_SOURCE_DIR} --sim $<TARGET_FILE:swarm_sim>
                 --work ${CMAKE_CURRENT_BINARY_DIR}/rerun_scenes)
set_tests_properties(campaign.rerun_scenes PROPERTIES LABELS campaign TIMEOUT 300)
