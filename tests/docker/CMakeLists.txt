# The Kubernetes base (docker/k8s) rendered offline by `kubectl kustomize` and checked for the
# invariants a deployment relies on (TLS + tokens on every non-loopback gRPC listener, probes,
# secret mounts, the headless Service, scrape annotations). Needs kubectl and python3-yaml, no
# cluster and no Docker engine.
find_program(LANDER_PYTHON3 python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(LANDER_PYTHON3 python3)
add_test(NAME docker.k8s_manifests
         COMMAND ${LANDER_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/k8s_manifests_test.py
                 ${PROJECT_SOURCE_DIR})
set_tests_properties(docker.k8s_manifests PROPERTIES LABELS unit TIMEOUT 120)

# Containerised tests: the images of docker/ built from the working tree and the compose stack
# (3 server replicas, trainer, Prometheus). Needs a Docker engine (started here when root and
# dockerd is installed) and docker-compose; skipped loudly (exit 77) when no engine can be had.
# RUN_SERIAL: the image build takes both cores for several minutes.
option(LANDER_DOCKER_TESTS "Register the containerised tests (label docker)" ON)
if(NOT LANDER_DOCKER_TESTS)
  return()
endif()

add_test(NAME docker.compose_stack
         COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/compose_stack_test.sh
                 ${PROJECT_SOURCE_DIR} ${CMAKE_CURRENT_BINARY_DIR}/compose_stack)
set_tests_properties(docker.compose_stack PROPERTIES
  LABELS docker
  SKIP_RETURN_CODE 77
  TIMEOUT 2400
  RUN_SERIAL ON
  RESOURCE_LOCK docker)
