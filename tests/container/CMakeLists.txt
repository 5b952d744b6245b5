# The container deployment, for real: builds deploy/Dockerfile with podman
# (on a debian:bookworm made by debootstrap), runs deploy/docker-compose.yml
# with podman-compose (vigild and 2 workers), runs the demo sweep through it
# from this build's CLI while a worker is killed, and compares the result
# with `vigil sweep run --preset demo`; restarts vigild's container during a
# second sweep; then down and up again (3 workers), and down -v. It installs
# podman and friends (Debian packages) when missing and needs root. Measured
# on 2 cores: ~75-95 s warm, ~3.5 min without the image but with a warm ccache,
# ~12 min from nothing (debootstrap, compiling inside the image). The
# host's ccache answers the image's compiles only while the host's packages
# equal the archive's: after a Debian point release (linux-libc-dev, libc6-dev
# newer in the image) every file compiles again, ~12 min; hence 40 min of
# TIMEOUT for a loaded machine. RUN_SERIAL because the image build wants
# both cores.
add_test(NAME container_deploy_test
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/run_test.sh
                 ${CMAKE_SOURCE_DIR} ${VIGIL_SHARED_MAPS_DIR} $<TARGET_FILE:vigil>)
set_tests_properties(container_deploy_test PROPERTIES TIMEOUT 2400 RUN_SERIAL TRUE)
