#!/usr/bin/env bash
# Write .dvc/plots/page.html, the page `dvc plots show` and `dvc plots diff` fill (.dvc/config:
# plots.html_template), with Vega, Vega-Lite and Vega-Embed inline: DVC's own page loads them
# from a CDN, so it is blank offline. Inline rather than beside the page, because DVC writes the
# page wherever -o (default dvc_plots/ in the current folder) says, and no relative path from
# there reaches the repository. Needs npm and the registry; run it only to change a version.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
# The versions DVC's own page loads (dvc_render/vega.py of dvc-render 1.0.2, requirements.lock),
# so the page draws what DVC's renderer was made for.
versions=(vega@5.20.2 vega-lite@5.2.0 vega-embed@6.18.2)
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
(cd "$scratch" && npm pack --silent "${versions[@]}" >/dev/null)
page="$root/.dvc/plots/page.html"
{
  # DVC fills {refresh_tag} and {plot_divs} wherever they stand; {scripts}, which would get its
  # CDN tags, is left out on purpose.
  cat <<EOF
<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
{refresh_tag}
<title>granular-impact: dvc plots</title>
<!-- ${versions[*]}, inline (BSD-3-Clause, .dvc/plots/README.md); written by scripts/vendor-vega.sh -->
EOF
  for version in "${versions[@]}"; do
    name="${version%@*}"
    mkdir "$scratch/$name"
    tar -xzf "$scratch/$name-${version#*@}.tgz" -C "$scratch/$name"
    # Without the source-map comment: the maps are not shipped, and a browser's tools would ask.
    printf '<script>\n%s\n</script>\n' \
      "$(grep -v '^//# sourceMappingURL=' "$scratch/$name/package/build/$name.min.js")"
  done
  cat <<'EOF'
<style>
  table { border-spacing: 15px; }
</style>
</head>
<body>
{plot_divs}
</body>
</html>
EOF
} >"$page"
echo "vendor-vega: wrote $page ($(wc -c <"$page") bytes)"
