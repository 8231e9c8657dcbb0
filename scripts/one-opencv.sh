#!/usr/bin/env bash
# Leaves exactly one OpenCV in the environment of PYTHON: opencv-python-headless.
# opencv-python (pulled by sapien's metadata) and opencv-python-headless both install the `cv2`
# package; when both are present, uninstalling either breaks the other, so all are removed and
# the headless build is reinstalled.
set -euo pipefail
py=${1:-python}
others=$("$py" -m pip list --format=freeze 2>/dev/null \
         | grep -iE '^opencv-(contrib-)?python(-headless)?==' | grep -viE '^opencv-python-headless==' || true)
if [ -n "$others" ]; then
    echo "opencv: removing $(echo "$others" | tr '\n' ' ')(clashes with opencv-python-headless)"
    version=$("$py" -m pip list --format=freeze 2>/dev/null | grep -i '^opencv-python-headless==' | cut -d= -f3 || true)
    names=$(echo "$others" | cut -d= -f1 | tr '\n' ' ')
    # shellcheck disable=SC2086
    "$py" -m pip uninstall -q -y $names opencv-python-headless
    "$py" -m pip install -q --no-deps --force-reinstall "opencv-python-headless${version:+==$version}"
fi
"$py" -c 'import cv2; print(f"opencv: {cv2.__version__} (headless) is the only OpenCV")'
