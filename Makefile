# ostnav: thin wrapper over CMake. Every target works on a fresh Debian bookworm machine as root.
#   make deps      install the Debian packages ostnav needs (skipped when already present)
#   make build     configure and build (Release) into build/, programs into build/bin/
#   make test      deps + build + every test through ctest
#   make demo      deps + build + run the main job on the virtual operating room
#                  (DEMO_SECONDS=N bounds its live parts, DEMO_STEPS=3,5 runs only some steps)
#   make bench     deps + build + run the benchmarks, JSON results into build/bench-results/
#   make format / make format-check   clang-format the sources / check they are formatted
#   make fuzz      libFuzzer (clang) on the NDI reply decoders for 60 s
#   make tsan      the core tests (transform repository concurrency) under ThreadSanitizer

BUILD_DIR ?= build
BUILD_TYPE ?= Release
JOBS ?= 2
CMAKE_FLAGS ?=

# Exactly the packages the build, the tests, the demo and the benchmarks use.
PACKAGES := \
  build-essential cmake ninja-build pkg-config clang-format \
  libeigen3-dev libopencv-dev libopencv-contrib-dev libapriltag-dev libvtk9-dev \
  libglfw3-dev libgl-dev libgl1-mesa-dri libceres-dev libusb-1.0-0-dev \
  nlohmann-json3-dev libspdlog-dev zlib1g-dev libtinyxml2-dev libgdcm-dev libcli11-dev \
  libgtest-dev libgmock-dev libbenchmark-dev libopenigtlink-dev \
  xvfb xauth

SOURCES := $(shell git ls-files '*.h' '*.cc' 2>/dev/null)

.PHONY: deps build test demo bench format format-check clean fuzz tsan

deps:
	@missing=$$(for p in $(PACKAGES); do \
	    dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed$$' || echo $$p; \
	  done); \
	if [ -z "$$missing" ]; then echo "deps: all $(words $(PACKAGES)) packages present"; \
	else echo "deps: installing $$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi

$(BUILD_DIR)/build.ninja:
	cmake -S . -B $(BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=$(BUILD_TYPE) $(CMAKE_FLAGS)

build: $(BUILD_DIR)/build.ninja
	cmake --build $(BUILD_DIR) -j $(JOBS)

test: deps
	$(MAKE) build
	cd $(BUILD_DIR) && ctest --output-on-failure -j $(JOBS)

demo: deps
	$(MAKE) build
	./tools/demo.sh $(BUILD_DIR)

bench: deps
	$(MAKE) build
	./bench/run.sh $(BUILD_DIR)

format:
	clang-format -i $(SOURCES)

format-check:
	clang-format --dry-run --Werror $(SOURCES)

# libFuzzer on the NDI decoders (clang, with address and undefined-behaviour sanitizers) for
# FUZZ_SECONDS, in its own build directory; new inputs go to a scratch corpus, never the seeds.
FUZZ_BUILD_DIR ?= build-fuzz
FUZZ_SECONDS ?= 60
# Only the fuzzer needs clang and its runtime, so they are not in PACKAGES.
FUZZ_PACKAGES := clang-14 libclang-rt-14-dev
fuzz: deps
	@missing=$$(for p in $(FUZZ_PACKAGES); do \
	    dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed$$' || echo $$p; \
	  done); \
	if [ -n "$$missing" ]; then echo "fuzz: installing $$missing"; \
	  apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends $$missing; \
	fi
	cmake -S . -B $(FUZZ_BUILD_DIR) -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
	  -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_C_COMPILER=clang-14 -DOSTNAV_FUZZ=ON \
	  -DOSTNAV_SANITIZE=address,undefined -DCMAKE_CXX_FLAGS='-fsanitize=fuzzer-no-link -fno-sanitize-recover=undefined'
	cmake --build $(FUZZ_BUILD_DIR) --target ndi_reply_fuzz -j $(JOBS)
	mkdir -p $(FUZZ_BUILD_DIR)/corpus
	$(FUZZ_BUILD_DIR)/bin/ndi_reply_fuzz -max_total_time=$(FUZZ_SECONDS) \
	  -dict=tests/fuzz/ndi_reply.dict $(FUZZ_BUILD_DIR)/corpus tests/fuzz/seeds

# ThreadSanitizer: the transform repository is read by many threads while device threads write.
tsan: deps
	cmake -S . -B build-tsan -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DOSTNAV_SANITIZE=thread
	cmake --build build-tsan --target core_tests -j $(JOBS)
	./build-tsan/bin/core_tests --gtest_filter='TransformRepository*'

clean:
	rm -rf $(BUILD_DIR)
