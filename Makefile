# The README's commands. Every target does its own set-up (scripts/bootstrap.sh: .venv with the
# pinned wheels, colcon build of src/ into ros2_ws/install), so each works on a fresh machine.
.PHONY: setup demo test

PYTEST_ARGS ?=
DEMO_ARGS ?=

setup:
	@bash scripts/bootstrap.sh

## make demo: the main job
demo: setup
	@scripts/with-env.sh vsd-run-inner vsd_bringup demo $(DEMO_ARGS)

## make test: every test (core, nodes, bags, integration)
test: setup
	@scripts/with-env.sh python -m pytest $(PYTEST_ARGS)
