# Sourced by the bench scripts that compare two commits (bench/commit_compare.sh,
# bench/output_compare.sh) from the repository root. commit_build COMMIT TARGET builds TARGET of
# COMMIT in Release, in a git worktree /tmp/demd_commit_SHA (kept between runs), and sets
# commit_dir to that folder.
commit_build() {
  local sha
  sha=$(git rev-parse --short "$1")
  commit_dir=/tmp/demd_commit_$sha
  [ -d "$commit_dir" ] || git worktree add --detach "$commit_dir" "$sha" > /dev/null 2>&1
  cmake -S "$commit_dir" -B "$commit_dir/build" -DCMAKE_BUILD_TYPE=Release > /dev/null
  cmake --build "$commit_dir/build" -j2 --target "$2" > /dev/null
}
