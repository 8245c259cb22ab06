#!/usr/bin/env bash
# Builds vdtm and renders the fly-around of the bundled sample_project into
# ./sample_project_flyaround.mp4 (frames in ./sample_project_flyaround_frames/). Re-running
# resumes: finished frames are kept.
set -euo pipefail
cd "$(dirname "$0")/.."
cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)" --target vdtm
./build/vdtm info sample_project
./build/vdtm flyaround sample_project -o sample_project_flyaround.mp4 "$@"
echo "Open $(pwd)/sample_project_flyaround.mp4"
