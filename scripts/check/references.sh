#!/usr/bin/env bash
# The repository must stand on its own: no tracked file may cite a document it does not hold.
#
# Fails (exit 1, one line per problem) if a tracked text file
#   1. names one of the design notes that lived outside the repository ("paper-notes", "ocp-facts",
#      a session's "issue-N note"), or a path into a sibling checkout ("../shared", "shared/design"), or
#   2. names a Markdown file (`*.md`) or a repository path under docs/, scripts/, examples/, crates/,
#      tests/, benches/, src/ or fuzz/ (each also under python/) that is not in the repository. A name is resolved against the
#      repository root, the citing file's folder, every crate (crates/NAME/) and docs/. Names of files
#      that vrpg *writes* (listed in `generated` below) are not citations and are skipped.
# This script is exempt from (1) (it has to spell the names). Run from anywhere: `bash scripts/check/references.sh`.
set -euo pipefail
cd "$(git -C "$(dirname "$0")" rev-parse --show-toplevel)"
self=scripts/check/references.sh
fail=0

# (1) names of documents outside the repository.
if hits=$(git grep --untracked -nIE 'paper-notes|ocp-facts|\.\./shared|shared/design|issue-?[0-9]+ note|issue note|see the note' -- . ":(exclude)$self"); then
    while IFS= read -r h; do echo "outside reference: $h"; done <<<"$hits"
    fail=1
fi

# (2) cited files that do not exist.
tracked=$(mktemp)
trap 'rm -f "$tracked"' EXIT
# Tracked files plus new files not ignored (so the check also works before `git add`; on a fresh clone
# this is exactly the tracked set). Their folders count as existing too (a citation may name a folder).
git ls-files -co --exclude-standard >"$tracked"
git ls-files -co --exclude-standard | awk -F/ '{p=""; for (i=1;i<NF;i++){p=(p==""?$i:p"/"$i); print p}}' | sort -u >>"$tracked"

# Output files vrpg writes into a run or study folder (docs/outputs.md, README "Output layout").
generated=" report.md "
crates=$(git ls-files -co --exclude-standard 'crates/*/Cargo.toml' | xargs -n1 dirname)

exists() { grep -qxF -- "$1" "$tracked"; }

# Normalise a/b/../c and ./ segments.
norm() {
    local IFS=/ part out=()
    for part in $1; do
        case "$part" in
            ''|.) ;;
            ..) [ ${#out[@]} -gt 0 ] && unset 'out[${#out[@]}-1]' ;;
            *) out+=("$part") ;;
        esac
    done
    echo "${out[*]}"
}

pattern='[A-Za-z0-9_./-]*[A-Za-z0-9_-]\.md|(\.\./)*(python/)?(docs|scripts|examples|crates|tests|benches|src|fuzz)/[A-Za-z0-9_./-]*[A-Za-z0-9_]\.(md|rs|py|sh|toml|json|txt)'
while IFS= read -r line; do
    file=${line%%:*}
    rest=${line#*:}
    lineno=${rest%%:*}
    name=${rest#*:}
    case "$name" in //*) continue ;; esac            # a URL's tail (https://host/…/README.md)
    case "$file" in *.lock|*.json|*.ttf) continue ;; esac
    case "$generated" in *" ${name##*/} "*) continue ;; esac
    dir=$(dirname "$file")
    ok=0
    for cand in "$name" "$dir/$name" "docs/$name" $(for c in $crates; do echo "$c/$name"; done); do
        if exists "$(norm "$cand")"; then ok=1; break; fi
    done
    if [ $ok -eq 0 ]; then
        echo "missing file: $file:$lineno names '$name', which the repository does not hold"
        fail=1
    fi
done < <(git grep --untracked -noIE "$pattern" -- . ":(exclude)$self" || true)

if [ $fail -ne 0 ]; then
    echo "references check FAILED: cite the paper (section, equation) or the repository's own docs/ instead" >&2
    exit 1
fi
echo "references check: ok"
