# AutoMesh for QGIS. Every target sets up what it needs (tools/setup.sh is idempotent).
#   make test     the whole suite (core without QGIS, plugin, algorithms, qgis_process, package), and lint
#   make demo     mesh the shipped sample with qgis_process into out/, with its AdH run and a vessel route
#   make package  dist/automesh-<version>.zip, installable with "Install from ZIP"
#   make install  link this checkout into your own default QGIS profile (make uninstall undoes it)
#   make bench    the speed and fidelity benchmarks (minutes; not part of the tests)
#   make screenshots  the dialog and map pictures of the README, from a real QGIS window under Xvfb

PY := .venv/bin/python
QGIS_PROCESS := .venv/bin/qgis_process
VERSION := $(shell sed -n 's/^version=//p' metadata.txt)
SAMPLE_URI := delimitedtext://file://$(CURDIR)/samples/harbour.csv?type=csv&delimiter=,&xField=lon&yField=lat&crs=EPSG:4326

.PHONY: setup test lint demo package install uninstall bench screenshots clean

setup:
	@./tools/setup.sh

lint: setup
	$(PY) -m ruff check .

test: setup lint
	QT_QPA_PLATFORM=offscreen $(PY) -m pytest

demo: setup
	@mkdir -p out
	@rm -f out/boundary.gpkg out/mesh.gpkg out/dropped.gpkg out/route.gpkg out/harbour.* out/mesh.png
	$(QGIS_PROCESS) --json run automesh:generatemesh -- \
	    "INPUT=$(SAMPLE_URI)" Z_FIELD=depth \
	    OPEN_BOUNDARIES=samples/harbour_open_boundaries.geojson DURATION=1 \
	    OUTPUT_BOUNDARY=out/boundary.gpkg OUTPUT_MESH=out/mesh.gpkg OUTPUT_DROPPED=out/dropped.gpkg \
	    OUTPUT_ADH=out/harbour.2dm > out/demo.json 2> out/demo.log || { cat out/demo.log; exit 1; }
	$(QGIS_PROCESS) --json run automesh:vesselroute -- MESH=out/harbour.2dm \
	    "START=-75.8,36.8865 [EPSG:4326]" "END=-75.8112,36.909 [EPSG:4326]" DRAFT=1.0 UNDER_KEEL=0.5 \
	    OUTPUT=out/route.gpkg > out/route.json 2> out/route.log || { cat out/route.log; exit 1; }
	@QT_QPA_PLATFORM=offscreen $(PY) tools/render_png.py out/mesh.png out/mesh.gpkg out/boundary.gpkg out/dropped.gpkg \
	    out/route.gpkg > /dev/null
	@$(PY) tools/demo_summary.py out/demo.json out/route.json

package: setup
	$(PY) tools/package.py dist/automesh-$(VERSION).zip

install: setup
	$(PY) tools/install.py install

uninstall:
	/usr/bin/python3 tools/install.py uninstall

bench: setup
	$(PY) bench/bench_speed.py --method adaptive
	$(PY) bench/bench_fidelity.py
	$(PY) bench/bench_user_data.py
	$(PY) bench/bench_stages.py

screenshots: setup
	$(PY) tools/desktop.py out/desktop > /dev/null
	cp out/desktop/dialog.png out/desktop/map.png docs/images/

clean:
	rm -rf out dist .pytest_cache
