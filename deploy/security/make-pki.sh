#!/usr/bin/env bash
# The DDS Security PKI of a stewart site (docs/security.md), with the openssl CLI only:
#   make-pki.sh OUT_DIR [--table FILE] [--protection sign|encrypt]
#       creates OUT_DIR: an identity CA and a separate permissions CA (EC P-256), the signed
#       governance, and for every identity of the table (deploy/security/permissions.toml) its
#       key, certificate (by the identity CA) and signed permissions (by the permissions CA).
#       Run again on an existing OUT_DIR it keeps the CAs and issues the identities still missing.
#   make-pki.sh OUT_DIR add NAME [--not-before YYYYmmddHHMMSSZ] [--not-after YYYYmmddHHMMSSZ]
#       issues (or re-issues, with a new key) identity NAME of the table; explicit validity
#       dates are for tests and rotations (default: now for site.days).
#   make-pki.sh OUT_DIR revoke NAME
#       revokes NAME: its certificate is marked revoked in the identity CA's database (CRL in
#       OUT_DIR/identity_ca.crl), its files are removed, and because Cyclone DDS 0.10 reads no
#       CRL the permissions CA is replaced and the governance and every remaining identity's
#       permissions are signed again: once the services restart with the new files, NAME's
#       old permissions no longer verify anywhere, so it cannot join.
# The CA keys stay in OUT_DIR/private (mode 700). Never put OUT_DIR in the source tree
# (deploy/security/pki*/ is ignored by git for local tries).
set -euo pipefail
here=$(cd "$(dirname "$0")" && pwd)
root=$(cd "$here/../.." && pwd)
tool="${STEWART_SECURITY_TOOL:-${STEWART_BUILD_DIR:-$root/build}/services/stewart-security/stewart-security}"
usage() { sed -n 2,21p "$0" >&2; exit 2; }
[ $# -ge 1 ] || usage
case "$1" in -h|--help) sed -n 2,21p "$0"; exit 0 ;; esac
out="$1"; shift
table="$here/permissions.toml" protection="" cmd="init" name="" not_before="" not_after=""
if [ $# -ge 1 ] && { [ "$1" = add ] || [ "$1" = revoke ]; }; then
  cmd="$1"; shift
  [ $# -ge 1 ] || { echo "make-pki: $cmd needs an identity NAME" >&2; exit 2; }
  name="$1"; shift
  [[ "$name" =~ ^[A-Za-z0-9_-]{1,64}$ ]] ||
    { echo "make-pki: '$name' is not an identity name (letters, digits, '-', '_')" >&2; exit 2; }
fi
while [ $# -gt 0 ]; do
  case "$1" in
    --table|--protection|--not-before|--not-after)
      [ $# -ge 2 ] || { echo "make-pki: $1 needs a value" >&2; exit 2; }
      case "$1" in
        --table) table="$2" ;; --protection) protection="$2" ;;
        --not-before) not_before="$2" ;; --not-after) not_after="$2" ;;
      esac
      shift ;;
    *) echo "make-pki: unknown argument $1" >&2; usage ;;
  esac
  shift
done
parent=$(cd "$(dirname "$out")" 2> /dev/null && pwd) ||
  { echo "make-pki: the parent directory of $out does not exist" >&2; exit 2; }
case "$parent/$(basename "$out")" in
  "$root"/deploy/security/pki*|"$root"/build/*|"$root"/build-*/*) ;;  # ignored by git
  "$root"|"$root"/*) echo "make-pki: $out is inside the source tree: keys must not land in git" >&2; exit 2 ;;
esac
command -v openssl > /dev/null || { echo "make-pki: openssl is missing (apt-get install openssl)" >&2; exit 2; }
[ -x "$tool" ] || { echo "make-pki: $tool missing: run bash deploy/build.sh first" >&2; exit 2; }
[ -r "$table" ] || { echo "make-pki: cannot read table $table" >&2; exit 2; }
case "$protection" in ""|sign|encrypt) ;; *) echo "make-pki: --protection is sign or encrypt" >&2; exit 2 ;; esac
for d in "$not_before" "$not_after"; do
  [ -z "$d" ] || [[ "$d" =~ ^[0-9]{14}Z$ ]] || { echo "make-pki: dates are YYYYmmddHHMMSSZ, got '$d'" >&2; exit 2; }
done
lines=$("$tool" table --table "$table")  # validates the table (file:line on error)
read -r _ org days site_protection <<< "$(grep '^site ' <<< "$lines")"
protection="${protection:-$site_protection}"
mkdir -p "$out/identities" "$out/private"
chmod 700 "$out/private"
out=$(cd "$out" && pwd)
priv="$out/private"
quiet() { "$@" > /dev/null 2> "$priv/openssl.err" || { cat "$priv/openssl.err" >&2; echo "make-pki: failed: $*" >&2; exit 1; }; }

# The identity CA's database, so that openssl ca can set dates and revoke.
write_ca_config() {
  cat > "$priv/identity_ca.cnf" << EOF
[ca]
default_ca = site
[site]
database = $priv/index.txt
serial = $priv/serial
new_certs_dir = $priv/issued
certificate = $out/identity_ca.pem
private_key = $priv/identity_ca.key
default_md = sha256
default_days = $days
default_crl_days = $days
policy = any
unique_subject = no
copy_extensions = none
[any]
organizationName = supplied
organizationalUnitName = supplied
commonName = supplied
EOF
}

new_ca() {  # new_ca KEY CERT CN
  quiet openssl ecparam -name prime256v1 -genkey -noout -out "$1"
  chmod 600 "$1"
  quiet openssl req -x509 -new -key "$1" -sha256 -days "$days" -subj "/O=$org/CN=$3" -out "$2"
}

sign() {  # sign XML P7S: S/MIME, text mode, by the permissions CA
  quiet openssl smime -sign -text -in "$1" -out "$2" -signer "$out/permissions_ca.pem" \
    -inkey "$priv/permissions_ca.key"
}

iso() { date -u -d "@$1" +%Y-%m-%dT%H:%M:%SZ; }
asn1_to_epoch() {  # YYYYmmddHHMMSSZ -> seconds
  local s="$1"
  date -u -d "${s:0:4}-${s:4:2}-${s:6:2} ${s:8:2}:${s:10:2}:${s:12:2}" +%s
}

governance() {
  "$tool" governance --table "$table" --protection "$protection" > "$out/governance.xml"
  sign "$out/governance.xml" "$out/governance.p7s"
}

permissions() {  # permissions NAME: the grant of NAME's certificate, for its validity
  local dir="$out/identities/$1" from to subject
  from=$(date -u -d "$(openssl x509 -in "$dir/cert.pem" -noout -startdate | cut -d= -f2)" +%s)
  to=$(date -u -d "$(openssl x509 -in "$dir/cert.pem" -noout -enddate | cut -d= -f2)" +%s)
  subject=$(openssl x509 -in "$dir/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//')
  "$tool" permissions --table "$table" --identity "$1" --subject "$subject" \
    --not-before "$(iso "$from")" --not-after "$(iso "$to")" > "$dir/permissions.xml"
  sign "$dir/permissions.xml" "$dir/permissions.p7s"
}

issue() {  # issue NAME: a new key, certificate and permissions
  local n="$1" dir="$out/identities/$1" start end
  awk -v n="$n" '$1 == "identity" && $2 == n { found = 1 } END { exit !found }' <<< "$lines" ||
    { echo "make-pki: no identity '$n' in $table" >&2; exit 2; }
  mkdir -p "$dir"
  quiet openssl ecparam -name prime256v1 -genkey -noout -out "$dir/key.pem"
  chmod 600 "$dir/key.pem"
  # OU=issue-SERIAL makes every issuance a subject of its own: permissions signed for a new
  # certificate of NAME never match an older (e.g. revoked) certificate of NAME.
  quiet openssl req -new -key "$dir/key.pem" -sha256 -subj "/O=$org/OU=issue-$(cat "$priv/serial")/CN=$n" \
    -out "$dir/cert.csr"
  start="${not_before:-$(date -u +%Y%m%d%H%M%SZ)}"
  if [ -n "$not_after" ]; then
    end="$not_after"
  else
    end=$(date -u -d "@$(( $(asn1_to_epoch "$start") + days * 86400 ))" +%Y%m%d%H%M%SZ)
  fi
  quiet openssl ca -batch -config "$priv/identity_ca.cnf" -in "$dir/cert.csr" \
    -out "$dir/cert.pem" -startdate "$start" -enddate "$end" -notext
  rm -f "$dir/cert.csr"
  permissions "$n"
  echo "make-pki: identity $n: $(openssl x509 -in "$dir/cert.pem" -noout -subject -nameopt RFC2253 | sed 's/^subject=//'), valid $start .. $end"
}

if [ ! -s "$out/identity_ca.pem" ]; then
  [ "$cmd" = init ] || { echo "make-pki: $out has no PKI yet: run make-pki.sh $out first" >&2; exit 2; }
  mkdir -p "$priv/issued"
  : > "$priv/index.txt"
  echo 1000 > "$priv/serial"
  new_ca "$priv/identity_ca.key" "$out/identity_ca.pem" "$org Identity CA"
  new_ca "$priv/permissions_ca.key" "$out/permissions_ca.pem" "$org Permissions CA"
  echo "make-pki: new identity CA and permissions CA in $out"
fi
write_ca_config
case "$cmd" in
  init)
    governance
    while read -r kind n _; do
      [ "$kind" = identity ] || continue
      [ -s "$out/identities/$n/cert.pem" ] && continue
      if grep -qxF "$n" "$priv/revoked" 2> /dev/null; then
        echo "make-pki: identity $n was revoked: not issued again (make-pki.sh $out add $n does)"
        continue
      fi
      issue "$n"
    done <<< "$lines"
    ;;
  add)
    governance
    issue "$name"
    if [ -f "$priv/revoked" ]; then grep -vxF "$name" "$priv/revoked" > "$priv/revoked.new" || true; mv "$priv/revoked.new" "$priv/revoked"; fi
    ;;
  revoke)
    cert="$out/identities/$name/cert.pem"
    [ -s "$cert" ] || { echo "make-pki: no identity $name in $out" >&2; exit 2; }
    quiet openssl ca -config "$priv/identity_ca.cnf" -revoke "$cert"
    quiet openssl ca -config "$priv/identity_ca.cnf" -gencrl -out "$out/identity_ca.crl"
    rm -rf "$out/identities/$name"
    echo "$name" >> "$priv/revoked"
    # Cyclone 0.10 reads no CRL: a new permissions CA makes the revoked identity's old,
    # still validly signed permissions worthless once every service has the new files.
    new_ca "$priv/permissions_ca.key" "$out/permissions_ca.pem" "$org Permissions CA"
    governance
    for dir in "$out"/identities/*/; do
      [ -s "$dir/cert.pem" ] && permissions "$(basename "$dir")"
    done
    echo "make-pki: revoked $name; new permissions CA: copy permissions_ca.pem, governance.p7s" \
      "and every identities/*/permissions.p7s to the services and restart them"
    ;;
esac
