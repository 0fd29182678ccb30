# Set-up shared by the test scripts (sourced, not run).

# npm_modules_current DIR: whether DIR/node_modules is the install of DIR/package-lock.json (a
# stamp of the lockfile's hash, written by ensure_npm_modules).
npm_modules_current() {
  local dir="$1" want have=""
  want="$(sha256sum "$dir/package-lock.json" | cut -d' ' -f1)"
  [ -f "$dir/node_modules/.absbench-lock.sha256" ] && have="$(cat "$dir/node_modules/.absbench-lock.sha256")"
  [ "$want" = "$have" ]
}

# ensure_npm_modules DIR: `npm ci` in DIR unless its node_modules is the lockfile's install
# already, so that a rerun is quick.
ensure_npm_modules() {
  local dir="$1"
  if ! npm_modules_current "$dir"; then
    (cd "$dir" && npm ci --no-audit --no-fund --loglevel=error)
    sha256sum "$dir/package-lock.json" | cut -d' ' -f1 > "$dir/node_modules/.absbench-lock.sha256"
  fi
}

# ensure_python_venv NAME PY VENV: creates the venv VENV with PY when missing and installs the
# pinned test requirements (python/requirements-test.txt) into it; NAME prefixes the messages.
ensure_python_venv() {
  local name="$1" py="$2" venv="$3"
  if ! "$py" -c 'import venv, ensurepip' 2>/dev/null; then
    echo "$name: $py has no venv/ensurepip module (Debian: apt-get install python3-venv)" >&2
    exit 2
  fi
  if [ ! -x "$venv/bin/python" ]; then
    "$py" -m venv "$venv"
  fi
  "$venv/bin/python" -m pip install --quiet --disable-pip-version-check -r python/requirements-test.txt
}
