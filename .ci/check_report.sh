#!/usr/bin/env bash
# After the smoke DAG: (1) every file under results/ and resources/ is a declared output of some rule;
# (2) `make report` writes one zip holding every table (results/tables/*.csv) and figure
# (results/figures/*) whose HTML references nothing on the network (it opens offline).
set -euo pipefail
cd "$(dirname "$0")/.."
SMK="--configfile config/smoke.yaml"
BIN=${BIN:-.venv/bin}   # set BIN to use another venv's snakemake directly instead of `make report`
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT

if ! "$BIN/snakemake" --profile workflow/profiles/default $SMK --summary > "$tmp/summary" 2> "$tmp/err"; then
  tail -20 "$tmp/err"; echo "check_report: snakemake --summary failed"; exit 1; fi
export LC_ALL=C   # one collation for sort and comm
awk 'NR>1{print $1}' "$tmp/summary" | sort > "$tmp/declared"
find results resources -type f ! -path results/report.zip | sort > "$tmp/found"
undeclared=$(comm -13 "$tmp/declared" "$tmp/found")
if [ -n "$undeclared" ]; then echo "check_report: files no rule declares as output:"; echo "$undeclared"; exit 1; fi
echo "check_report: all $(wc -l < "$tmp/found") files under results/ and resources/ are declared outputs"

if [ "$BIN" = .venv/bin ]; then make report SMK="$SMK"; else
  "$BIN/snakemake" --profile workflow/profiles/default -j1 $SMK
  "$BIN/snakemake" --profile workflow/profiles/default $SMK --report results/report.zip; fi
unzip -q results/report.zip -d "$tmp/zip"
html="$tmp/zip/report/report.html"
test -s "$html" || { echo "check_report: report/report.html missing from results/report.zip"; exit 1; }
if grep -qE "<(script|link|img|iframe)[^>]*(src|href)=[\"']?(https?:)?//" "$html"; then
  echo "check_report: report.html loads something from the network"; exit 1; fi
missing=0
for f in results/tables/*.csv results/figures/*; do
  if ! find "$tmp/zip/report/data" -name "$(basename "$f")" | grep -q .; then
    echo "check_report: $f is not in the report"; missing=1; fi
done
[ "$missing" = 0 ] || exit 1
echo "check_report: results/report.zip ($(du -h results/report.zip | cut -f1)) holds every table and figure, offline"

# the report on a machine without a headless browser (HOPLIB_NO_BROWSER=1 hides the installed one): the
# screenshot rule is not defined there, and the report still builds, without the screenshot
if ! HOPLIB_NO_BROWSER=1 "$BIN/snakemake" --profile workflow/profiles/default $SMK --report "$tmp/nobrowser.zip" \
    > "$tmp/nb_out" 2>&1; then
  tail -20 "$tmp/nb_out"; echo "check_report: the report fails on a machine without a headless browser"; exit 1; fi
unzip -q "$tmp/nobrowser.zip" -d "$tmp/nb"
if find "$tmp/nb" -name viewer.png | grep -q .; then
  echo "check_report: the report without a browser holds a screenshot"; exit 1; fi
echo "check_report: the report builds without a headless browser too (no screenshot)"
