# Copy to .github/workflows/sweep.yml of a leaderboard repository (deploy/github-actions/README.md): a
# matrix over the shards, one artifact per shard, and a merge job that gates on `dpbench check`.
name: dpbench sweep
on:
  pull_request:
  workflow_dispatch:
env:
  SCENARIO: scenarios/robustness.toml
  N: 4
jobs:
  shard:
    runs-on: ubuntu-latest
    strategy:
      fail-fast: false
      matrix:
        k: [1, 2, 3, 4]
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - run: cargo install --path . --locked
      - run: deploy/sweep.sh shard "$SCENARIO" "${{ matrix.k }}" "$N" shards
      - uses: actions/upload-artifact@v4
        with:
          name: shard-${{ matrix.k }}-of-${{ env.N }}
          path: shards/shard-${{ matrix.k }}-of-${{ env.N }}
  merge:
    needs: shard
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: dtolnay/rust-toolchain@stable
      - run: cargo install --path . --locked
      - uses: actions/download-artifact@v4
        with:
          path: shards
      - run: deploy/sweep.sh merge "$SCENARIO" "$N" shards merged
      - uses: actions/upload-artifact@v4
        with:
          name: merged
          path: merged
      - run: dpbench check --baseline baselines/robustness.csv merged/scores.parquet
