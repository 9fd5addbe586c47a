# pre-commit hooks of pkmcli; docs/ci.md shows the three lines of a
# .pre-commit-config.yaml that use them, and how to change the file pattern.
#
# `language: system`: the hooks run the `pkm` of the environment the commit
# is made in (the team's own pinned pkmcli, the one its CI runs), so the
# hook and CI never disagree about a file and no second environment with
# NumPy, SciPy and numba is built. Without pkmcli installed, set
# `language: python` in your .pre-commit-config.yaml: pre-commit then
# installs pkmcli at the `rev` into an environment of its own.

# Robot files: YAML and URDF files directly in a folder named robots/
# (robots/baselines/*.json and other folders are not matched).
- id: pkm-validate
  name: pkm validate (robot files)
  description: Check robot YAML and URDF files; one FILE:LINE:COL line per problem.
  entry: pkm validate
  language: system
  files: (^|/)robots/[^/]*\.(ya?ml|urdf)$

# Opt-in, slower (a second or more per robot file): for each robot file of
# the commit that has a baseline, robots/X.yaml → robots/baselines/X.json and
# robots/X.urdf → robots/baselines/X.urdf.json, recompute the baseline's
# cases and fail when a value moved (pkm check; a file without a baseline is
# left out). Needs a POSIX shell.
- id: pkm-check
  name: pkm check (regression baselines)
  description: Recompute the robot files' regression baselines; fail when a value moved beyond rtol.
  entry: >-
    sh -c 'status=0; for f in "$@"; do
    b="$(dirname "$f")/baselines/$(basename "$f" .yaml).json";
    if [ -f "$b" ]; then pkm check "$f" --baseline "$b" || status=1; fi;
    done; exit $status' pkm-check
  language: system
  files: (^|/)robots/[^/]*\.(ya?ml|urdf)$
