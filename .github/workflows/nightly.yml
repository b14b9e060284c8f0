# The nightly regression (harness nightly): every enrolled object x 10 seeds x three sensor-noise
# levels on the simulated hand, the report uploaded as an artifact, and the job red when an object
# got worse than the last green night (its summary.json is kept in the Actions cache as the
# baseline; a red night does not replace it, so a regression cannot become the new normal).
name: nightly

on:
  schedule:
    - cron: "17 2 * * *"  # 02:17 UTC every day
  workflow_dispatch: {}

jobs:
  nightly:
    runs-on: ubuntu-latest
    timeout-minutes: 120
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
          cache: pip
      - name: Install
        run: python -m pip install -e .
      - name: Restore the last green night's summary (the baseline)
        uses: actions/cache/restore@v4
        with:
          path: reports/nightly/*/summary.json
          key: nightly-baseline-${{ github.run_id }}
          restore-keys: nightly-baseline-
      - name: Run the nightly
        run: >-
          harness nightly --objects all --seeds 10 --noise none,default,high --workers 2
          --out reports/nightly --db ${{ runner.temp }}/harness.sqlite
      - name: Upload the report
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: nightly-report-${{ github.run_id }}
          path: reports/nightly
          if-no-files-found: ignore
      - name: Keep this night's summary as the next baseline
        if: success()
        uses: actions/cache/save@v4
        with:
          path: reports/nightly/*/summary.json
          key: nightly-baseline-${{ github.run_id }}
