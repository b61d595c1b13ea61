# Strata: the two commands of the README, and a few more.
#   make demo   set up everything, then build the sample artifact, render it and export a print
#   make test   set up everything, then run every test (C++, Blender 3.4, bpy 4.5, real window)
.PHONY: demo test setup build bench figures clean

setup:
	scripts/setup.sh

build: setup

demo: setup
	blender --background --factory-startup --python-exit-code 1 --python scripts/demo.py -- --build build --out out/demo

test: setup
	python3 scripts/run_tests.py

# docs/figures/: the paper's figures from our renderers, screenshots of a real Blender window
# (also of the README's first session, clicked through), and the Figure 5 plots from BENCHMARKS.md
figures: setup
	xvfb-run -a -s "-screen 0 1280x1024x24" blender --factory-startup --python-exit-code 1 --python scripts/figures.py -- --build build --out docs/figures
	xvfb-run -a -s "-screen 0 1280x1024x24" blender --factory-startup --python scripts/first_session.py -- --build build --out docs/figures
	.venv/bin/python scripts/plot_benchmarks.py --benchmarks BENCHMARKS.md --out docs/figures

bench: setup
	cmake -S . -B build-bench -G Ninja -DCMAKE_BUILD_TYPE=Release -DSTRATA_BUILD_BENCH=ON -DSTRATA_BUILD_TESTS=OFF
	cmake --build build-bench
	@echo "benchmark programs are in build-bench/ (see BENCHMARKS.md for how each is run)"

clean:
	rm -rf build build-bench out
