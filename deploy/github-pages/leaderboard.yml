# GitHub Pages workflow template for the dpbench leaderboard site (docs/site.md).
# Copy to .github/workflows/leaderboard.yml; in Settings → Pages, set Source to "GitHub Actions".
name: leaderboard site

on:
  push:
    branches: [main]
  workflow_dispatch:

permissions:
  contents: read
  pages: write
  id-token: write

concurrency:
  group: pages
  cancel-in-progress: true

env:
  # the boards to publish: scenario files under scenarios/
  SCENARIOS: "robustness robustness_v2 performance performance_v2 stabilization"

jobs:
  build:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - name: Rust toolchain
        run: rustup toolchain install stable --profile minimal && rustup default stable
      - name: Python (the example submission)
        run: python3 --version
      - name: Build dpbench
        run: cargo build --release --locked
      - name: Run the scenarios
        run: |
          reports=""
          for s in $SCENARIOS; do
            ./target/release/dpbench run "scenarios/$s.toml" --out "target/pages/reports/$s"
            reports="$reports target/pages/reports/$s"
          done
          echo "REPORTS=$reports" >> "$GITHUB_ENV"
      - name: Build the site
        run: ./target/release/dpbench site $REPORTS --out target/pages/site
      - uses: actions/configure-pages@v5
      - uses: actions/upload-pages-artifact@v3
        with:
          path: target/pages/site

  deploy:
    needs: build
    runs-on: ubuntu-latest
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - id: deployment
        uses: actions/deploy-pages@v4
