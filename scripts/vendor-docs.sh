#!/usr/bin/env bash
# Fetch the documentation pages' front-end assets again from the npm registry into
# app/api/static/vendor/<name>-<version>/ (what app.api.docs.VENDORED lists). Needs `npm` (only
# to download the tarballs: nothing is built). The files are committed, so an install needs neither
# npm nor the network. After a version change, update VENDORED in app/api/docs.py and delete the old folder.
#
#   bash scripts/vendor-docs.sh [SWAGGER_UI_VERSION] [REDOC_VERSION]
set -euo pipefail
cd "$(dirname "$0")/.."
swagger=${1:-5.36.0}
redoc=${2:-2.5.4}
vendor=app/api/static/vendor
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

fetch() {  # package version destination files...
  local package=$1 version=$2 dest=$3; shift 3
  (cd "$work" && npm pack --silent "$package@$version" >/dev/null && mkdir -p "$package" && tar xzf "$package-$version.tgz" -C "$package")
  mkdir -p "$dest"
  for file in "$@"; do cp "$work/$package/package/$file" "$dest/"; done
}

fetch swagger-ui-dist "$swagger" "$vendor/swagger-ui-dist-$swagger" \
  swagger-ui-bundle.js swagger-ui.css favicon-32x32.png LICENSE NOTICE swagger-ui-bundle.js.LICENSE.txt
fetch redoc "$redoc" "$vendor/redoc-$redoc" \
  bundles/redoc.standalone.js bundles/redoc.standalone.js.LICENSE.txt LICENSE
ls -l "$vendor"/*
