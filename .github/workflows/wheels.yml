# The Python distributions on a public forge: the pure-Rust abi3 wheel (every CPython from 3.9)
# for Linux x86_64 and aarch64, macOS (Apple silicon and Intel) and Windows, built by maturin's
# own action (in a manylinux container on Linux); the CGAL wheel for Linux x86_64 by
# scripts/build_wheels (auditwheel bundles GMP, MPFR and TBB); the sdist. Each wheel is then
# installed on a runner without a Rust toolchain on PATH and reconstructs the sample tree.
# This machine cannot run this file; .ci/run runs scripts/test_wheels, the Linux x86_64 part.
name: wheels

on:
  push:
    tags: ["v*"]
  pull_request:
    paths: ["python/**", "src/**", "cpp/**", "build.rs", "Cargo.*", "scripts/build_wheels"]
  workflow_dispatch:

jobs:
  pure-rust:
    name: pure Rust, ${{ matrix.platform.name }}
    runs-on: ${{ matrix.platform.runner }}
    strategy:
      fail-fast: false
      matrix:
        platform:
          - { name: linux-x86_64, runner: ubuntu-24.04, target: x86_64 }
          - { name: linux-aarch64, runner: ubuntu-24.04-arm, target: aarch64 }
          - { name: macos-arm64, runner: macos-14, target: aarch64 }
          - { name: macos-x86_64, runner: macos-13, target: x86_64 }
          - { name: windows-x86_64, runner: windows-2022, target: x64 }
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.9"
      - uses: PyO3/maturin-action@v1
        with:
          working-directory: python
          target: ${{ matrix.platform.target }}
          manylinux: "2_28"
          args: --release --strip --no-default-features --features abi3 --out ../dist
      - uses: actions/upload-artifact@v4
        with:
          name: wheel-pure-${{ matrix.platform.name }}
          path: dist/*.whl

  cgal-linux:
    name: CGAL, linux-x86_64
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - run: scripts/build_wheels --python python3 --only cgal
      - uses: actions/upload-artifact@v4
        with:
          name: wheel-cgal-linux-x86_64
          path: dist/*.whl

  sdist:
    runs-on: ubuntu-24.04
    steps:
      - uses: actions/checkout@v4
      - uses: PyO3/maturin-action@v1
        with:
          command: sdist
          args: -m python/Cargo.toml --out dist
      - uses: actions/upload-artifact@v4
        with:
          name: sdist
          path: dist/*.tar.gz

  try:
    name: install without a toolchain, ${{ matrix.runner }}, CPython ${{ matrix.python }}
    needs: [pure-rust, cgal-linux]
    runs-on: ${{ matrix.runner }}
    strategy:
      fail-fast: false
      matrix:
        runner: [ubuntu-24.04, ubuntu-24.04-arm, macos-14, macos-13, windows-2022]
        python: ["3.9", "3.13"]
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: ${{ matrix.python }}
      - uses: actions/download-artifact@v4
        with:
          path: dist
          merge-multiple: true
      - name: install from the wheels alone (no index for crownshape) and reconstruct the sample
        shell: bash
        run: |
          python -m venv bare
          if [ -d bare/Scripts ]; then bin=bare/Scripts; else bin=bare/bin; fi
          "$bin/python" -m pip install --only-binary=:all: numpy
          "$bin/python" -m pip install --only-binary=:all: --no-index --find-links dist crownshape
          # The runner's own cargo and compilers are off PATH for the check.
          PATH="$PWD/$bin" "$bin/python" -c "
          import crownshape
          points = crownshape.read_points('data/sample_tree.xyz')
          crown = crownshape.reconstruct(points)
          assert crown.valid and crown.volume > 0, crown
          print(crownshape.backends(), crown)
          "

  publish:
    if: startsWith(github.ref, 'refs/tags/v')
    needs: [try, sdist]
    runs-on: ubuntu-24.04
    environment: pypi
    permissions:
      id-token: write
    steps:
      - uses: actions/download-artifact@v4
        with:
          path: dist
          merge-multiple: true
      - uses: pypa/gh-action-pypi-publish@release/v1
