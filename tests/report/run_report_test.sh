#!/usr/bin/env bash
# the main job's report renders in headless Chromium (Debian's chromium): every chart
# loads, and nothing is wider than a 1366-pixel laptop screen. A wrapper page (test-only; the
# report itself has no scripts) loads the report in a frame and records what it finds.
#   run_report_test.sh BIN_DIR SOURCE_DIR [KEEP_DIR]
set -euo pipefail
bin=$1 src=$2 keep=${3:-}
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
chromium=$(command -v chromium || command -v chromium-browser || true)
[[ -n "$chromium" ]] || { echo "chromium is not installed (scripts/install-deps.sh installs it)"; exit 1; }
"$src/recipes/run-main-job.sh" "$bin" "$work/out" > "$work/main-job.txt" 2>&1 || { cat "$work/main-job.txt"; exit 1; }
cat > "$work/out/check.html" <<'HTML'
<!DOCTYPE html>
<html><body style="margin:0">
<iframe id="f" src="report.html" style="width:1366px;height:768px;border:0"></iframe>
<script>
const f = document.getElementById('f');
f.addEventListener('load', () => {
  const d = f.contentDocument, w = f.contentWindow.innerWidth;
  const imgs = Array.from(d.images);
  const broken = imgs.filter(i => !(i.complete && i.naturalWidth > 0)).map(i => i.getAttribute('src'));
  const wide = Array.from(d.body.querySelectorAll('*'))
    .filter(e => e.getBoundingClientRect().right > w + 0.5).map(e => e.tagName + ' ' + (e.getAttribute('src') || ''));
  const out = {images: imgs.length, broken: broken, wide: wide, page_width: d.documentElement.scrollWidth, view_width: w};
  document.body.setAttribute('data-result', JSON.stringify(out));
});
</script></body></html>
HTML
flags=(--headless --no-sandbox --disable-gpu --allow-file-access-from-files --hide-scrollbars)
dom=$("$chromium" "${flags[@]}" --virtual-time-budget=20000 --dump-dom "file://$work/out/check.html" 2>/dev/null)
result=$(printf '%s' "$dom" | grep -o 'data-result="[^"]*"' | sed -e 's/^data-result="//' -e 's/"$//' -e 's/&quot;/"/g')
echo "chromium: $result"
[[ -n "$result" ]] || { echo "the check page did not run"; exit 1; }
fail=0
images=$(printf '%s' "$result" | sed -n 's/.*"images":\([0-9]*\).*/\1/p')
charts=$(grep -c '<img ' "$work/out/report.html")
((images == charts && images >= 10)) || { echo "report has $charts charts, $images images seen"; fail=1; }
printf '%s' "$result" | grep -q '"broken":\[\]' || { echo "charts that did not load: $result"; fail=1; }
printf '%s' "$result" | grep -q '"wide":\[\]' || { echo "elements wider than the screen: $result"; fail=1; }
grep -q '<script' "$work/out/report.html" && { echo "the report has a script"; fail=1; }
grep -Eq '(src|href)="https?:' "$work/out/report.html" && { echo "the report reaches the network"; fail=1; }
"$chromium" "${flags[@]}" --window-size=1366,4000 --screenshot="$work/report.png" "file://$work/out/report.html" \
  >/dev/null 2>&1 || { echo "no screenshot"; fail=1; }
if [[ -n "$keep" ]]; then mkdir -p "$keep" && cp -r "$work/out" "$work/report.png" "$keep/"; fi
exit $fail
