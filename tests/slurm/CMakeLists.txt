# deploy/slurm/vigil-workers.sbatch on a real one-node Slurm that the test
# starts and stops itself (slurmctld, slurmd and munged from Debian's
# slurm-wlm and munge, on a generated slurm.conf in a temporary folder):
# the demo sweep with longer trials, workers started only by sbatch, one
# array job cancelled midway, one job stopped by its time limit's
# --signal, and the export compared with a one-process run. Needs root.
# Measured on this 2-core machine shared with other builds (load 8-10):
# 96-108 s, of which the sweep ~45 s and the one-process reference ~20 s;
# 200-250 s at load 12-14 under `nice`.
# RUN_SERIAL: its jobs take both CPUs of the one node, and a loaded machine
# makes the midway cancel and the time limit's signal land late.
add_test(NAME slurm_deploy_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_test.sh
                 ${CMAKE_SOURCE_DIR} ${VIGIL_SHARED_MAPS_DIR}
                 $<TARGET_FILE:vigil> $<TARGET_FILE:vigild> $<TARGET_FILE:vigil-worker>)
set_tests_properties(slurm_deploy_test PROPERTIES TIMEOUT 600 RUN_SERIAL TRUE)
