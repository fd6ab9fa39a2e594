#!/usr/bin/env bash
# The compose deployment's site PKI (the pki service of compose.yaml; docs/deploy.md). Made
# once with deploy/security/make-pki.sh on the CA volume (/pki/ca/site: both CA keys live
# there and nowhere else); then each service's own volume (/pki/<service>/site) gets the two
# CA certificates, the signed governance and that service's identity only, so that no
# service container holds a CA key or another service's key. Run again, it changes nothing
# that is already in place (a restart of the deployment does not rewrite files a service may
# be reading); each volume is filled through a temporary directory and one rename.
# Platform 0 (compose.yaml runs one platform).
set -euo pipefail
site=/pki/ca/site
if [ ! -s "$site/governance.p7s" ]; then
  bash /usr/local/share/stewart/security/make-pki.sh "$site"
fi
for pair in plant:plant-0 controller:controller-0 cueing:cueing-0 recorder:recorder \
            host:host-0 operator:operator-0; do
  volume="/pki/${pair%%:*}" id="${pair#*:}"
  [ -d "$volume" ] && [ -w "$volume" ] || { echo "pki: $volume is not a writable volume" >&2; exit 2; }
  [ -s "$site/identities/$id/key.pem" ] || { echo "pki: $site has no identity $id" >&2; exit 2; }
  if cmp -s "$site/identities/$id/cert.pem" "$volume/site/identities/$id/cert.pem" &&
     cmp -s "$site/governance.p7s" "$volume/site/governance.p7s"; then
    continue
  fi
  tmp="$volume/.site.$$"
  rm -rf "$tmp"
  mkdir -p "$tmp/identities"
  cp "$site/identity_ca.pem" "$site/permissions_ca.pem" "$site/governance.p7s" "$tmp/"
  cp -rp "$site/identities/$id" "$tmp/identities/"
  rm -rf "$volume/site.old"
  [ -d "$volume/site" ] && mv "$volume/site" "$volume/site.old"
  mv "$tmp" "$volume/site"
  rm -rf "$volume/site.old"
  echo "pki: $volume/site holds identity $id"
done
