#!/usr/bin/env bash
# Sets up bubble-render on Debian 12 (or newer): the system packages it needs, a virtual
# environment in .venv and the package in it. Safe to run again: it only adds what is missing.
#   ./setup.sh          the renderer
#   ./setup.sh --dev    the renderer, the test tools (pytest, ruff, mypy, trimesh, Chromium; the
#                       Python ones at the versions of dev-constraints.txt) and the denoiser
set -euo pipefail
cd "$(dirname "$0")"

extras=""
constraints=()
if [[ "${1:-}" == "--dev" ]]; then
    extras="[test,denoise]"
    # the test tools at the exact versions of dev-constraints.txt: the same verdict on any machine
    constraints=(--constraint dev-constraints.txt)
fi

missing=()
python3 -c "import ensurepip, venv" 2>/dev/null || missing+=(python3-venv)
# drjit's LLVM backend needs libLLVM 17 or newer; Debian 12's default (15) aborts the process.
if ! ls /usr/lib/*-linux-gnu/libLLVM*.so* 2>/dev/null | grep -qE 'libLLVM(-|\.so\.)(1[7-9]|[2-9][0-9])'; then
    missing+=(libllvm19)
fi
# the tests load the review page (--stage preview) in a real headless browser
if [[ "${1:-}" == "--dev" ]] && ! command -v chromium >/dev/null; then
    missing+=(chromium)
fi
if ((${#missing[@]})); then
    if [[ $(id -u) == 0 ]] && command -v apt-get >/dev/null; then
        echo "setup: installing ${missing[*]} with apt-get" >&2
        apt-get update -qq
        DEBIAN_FRONTEND=noninteractive apt-get install -y -qq "${missing[@]}" >/dev/null
    else
        echo "setup: missing ${missing[*]}; as root run: apt-get update && apt-get install ${missing[*]}" >&2
        if [[ " ${missing[*]} " == *" python3-venv "* ]]; then exit 1; fi
        if [[ " ${missing[*]} " == *" libllvm19 "* ]]; then
            echo "setup: without libLLVM 17+ bubble-render renders with the slower scalar_rgb variant" >&2
        fi
    fi
fi

[[ -x .venv/bin/python ]] || python3 -m venv .venv
.venv/bin/python -m pip install --quiet --disable-pip-version-check "${constraints[@]}" \
    --editable ".${extras}"
