#!/usr/bin/env bash
# Makes everything DDS Security needs for one BRIDS deployment, with openssl:
#
#   deploy/security/make_certs.sh --out DIR [--agents N] [--domains MIN-MAX (0-230)] [--days D]
#                                 [--access FILE] [--org NAME]
#
#   DIR/ca.cert.pem, DIR/ca.key.pem     the deployment's CA (identity and permissions CA);
#                                       keep ca.key.pem off the robots' machines
#   DIR/identities/<node>.{cert,key}.pem  one identity per node: every kind in the access
#                                       file; agents and emulated e-pucks one per robot id,
#                                       agent-1 .. agent-N and epuck_emulator-1 ..
#                                       epuck_emulator-N (default N 30)
#   DIR/governance.xml, .p7s            authentication required, discovery, liveliness and
#                                       every topic encrypted, read and write access control
#   DIR/permissions.xml, .p7s           one grant per identity from the access file
#                                       (deploy/security/access.txt), default DENY
#
# Then set `security { enabled: true dir: "DIR" }` in the deployment config (or
# --set security.enabled=true --set security.dir=DIR) and copy DIR (without ca.key.pem) to
# every machine. Re-running with the same DIR keeps the CA and the existing identities and
# re-signs the documents (e.g. after editing access.txt or raising --agents).
set -euo pipefail
set -f  # "*" in the access file is a word, not a glob
HERE="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
OUT=""
AGENTS=30
DOMAINS="0-230"  # Cyclone's access control accepts domain ids 0..230
DAYS=3650
ACCESS="$HERE/access.txt"
ORG="BRIDS"
usage() { sed -n '2,24p' "$0" | sed 's/^# \{0,1\}//'; }
while [ $# -gt 0 ]; do
  case "$1" in
    --out) OUT="$2"; shift 2 ;;
    --agents) AGENTS="$2"; shift 2 ;;
    --domains) DOMAINS="$2"; shift 2 ;;
    --days) DAYS="$2"; shift 2 ;;
    --access) ACCESS="$2"; shift 2 ;;
    --org) ORG="$2"; shift 2 ;;
    -h|--help) usage; exit 0 ;;
    *) echo "error: unknown argument '$1' (try --help)" >&2; exit 2 ;;
  esac
done
[ -n "$OUT" ] || { echo "error: --out DIR is required (try --help)" >&2; exit 2; }
case "$AGENTS" in ''|*[!0-9]*) echo "error: --agents needs a whole number, got '$AGENTS'" >&2; exit 2 ;; esac
if ! [[ "$DOMAINS" =~ ^([0-9]+)-([0-9]+)$ ]]; then
  echo "error: --domains needs MIN-MAX, got '$DOMAINS'" >&2; exit 2
fi
DMIN="${BASH_REMATCH[1]}"; DMAX="${BASH_REMATCH[2]}"
if [ "$DMAX" -gt 230 ] || [ "$DMIN" -gt "$DMAX" ]; then
  echo "error: --domains $DOMAINS: need MIN <= MAX <= 230 (Cyclone's access control limit)" >&2; exit 2
fi
[ -f "$ACCESS" ] || { echo "error: $ACCESS: no such access file" >&2; exit 2; }
command -v openssl >/dev/null || { echo "error: openssl not found (apt-get install openssl)" >&2; exit 2; }

mkdir -p "$OUT/identities"
umask 077
ca_key="$OUT/ca.key.pem"; ca_cert="$OUT/ca.cert.pem"
if [ ! -f "$ca_cert" ]; then
  openssl req -x509 -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 -days "$DAYS" -subj "/O=$ORG/CN=$ORG CA" \
    -keyout "$ca_key" -out "$ca_cert" 2>/dev/null
fi
[ -f "$ca_key" ] || { echo "error: $ca_key missing: cannot sign with an existing CA without its key" >&2; exit 2; }

# access.txt -> "kind<TAB>publish<TAB>subscribe" lines, checked.
TOPICS="pose frame truth action estop episode operator episode_stats qtable qtable_merged episode_record telemetry robot_truth qtable_partial frame_sampled"
parse_access() {
  local n=0
  while IFS= read -r line || [ -n "$line" ]; do
    n=$((n + 1))
    line="${line%%#*}"
    [ -z "${line//[[:space:]]/}" ] && continue
    IFS='|' read -r kind pub sub extra <<<"$line"
    kind="$(echo "$kind" | xargs)"
    if [ -z "$kind" ] || [ -z "${sub+x}" ] || [ -n "${extra:-}" ]; then
      echo "error: $ACCESS:$n: expected 'kind | publish | subscribe'" >&2; exit 2
    fi
    for t in $pub $sub; do
      case " * - $TOPICS " in *" $t "*) ;; *) echo "error: $ACCESS:$n: unknown topic '$t'" >&2; exit 2 ;; esac
    done
    printf '%s\t%s\t%s\n' "$kind" "$(echo $pub)" "$(echo $sub)"
  done <"$ACCESS"
}
ACCESS_LINES="$(parse_access)"

# Kinds with one process per robot id (the launcher names them <kind>-<id>).
PER_ROBOT_KINDS="agent epuck_emulator"
identities() {
  while IFS=$'\t' read -r kind _ _; do
    case " $PER_ROBOT_KINDS " in
      *" $kind "*) for i in $(seq 1 "$AGENTS"); do echo "$kind-$i $kind"; done ;;
      *) echo "$kind $kind" ;;
    esac
  done <<<"$ACCESS_LINES"
}

for_kind() {  # kind field(2=publish,3=subscribe) -> topic names
  local list
  list="$(awk -F'\t' -v k="$1" -v f="$2" '$1 == k { print $f }' <<<"$ACCESS_LINES")"
  [ "$list" = "-" ] && return 0
  [ "$list" = "*" ] && list="$TOPICS"
  for t in $list; do echo "brids/$t"; done
}

topics_xml() {  # element (publish|subscribe), topic names on stdin
  local names
  names="$(cat)"
  [ -z "$names" ] && return 0
  echo "        <$1><topics>"
  for t in $names; do echo "          <topic>$t</topic>"; done
  echo "        </topics></$1>"
}

not_before="$(date -u -d "-1 day" +%Y-%m-%dT%H:%M:%S)"  # tolerate clock skew between machines
not_after="$(date -u -d "+$DAYS days" +%Y-%m-%dT%H:%M:%S)"
{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">'
  echo '  <permissions>'
  while read -r name kind; do
    key="$OUT/identities/$name.key.pem"; cert="$OUT/identities/$name.cert.pem"
    if [ ! -f "$cert" ]; then
      openssl req -newkey ec -pkeyopt ec_paramgen_curve:prime256v1 -nodes -sha256 -subj "/O=$ORG/CN=$name" -keyout "$key" \
        -out "$OUT/identities/$name.csr" 2>/dev/null
      openssl x509 -req -sha256 -days "$DAYS" -in "$OUT/identities/$name.csr" -CA "$ca_cert" \
        -CAkey "$ca_key" -CAcreateserial -out "$cert" 2>/dev/null
      rm -f "$OUT/identities/$name.csr"
    fi
    echo "    <grant name=\"$name\">"
    echo "      <subject_name>CN=$name,O=$ORG</subject_name>"
    echo "      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>"
    echo "      <allow_rule>"
    echo "        <domains><id_range><min>$DMIN</min><max>$DMAX</max></id_range></domains>"
    for_kind "$kind" 2 | topics_xml publish
    for_kind "$kind" 3 | topics_xml subscribe
    echo "      </allow_rule>"
    echo "      <default>DENY</default>"
    echo "    </grant>"
  done < <(identities)
  echo '  </permissions>'
  echo '</dds>'
} >"$OUT/permissions.xml"

cat >"$OUT/governance.xml" <<GOV
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance" xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>$DMIN</min><max>$DMAX</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
        <topic_rule>
          <topic_expression>*</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>ENCRYPT</metadata_protection_kind>
          <data_protection_kind>ENCRYPT</data_protection_kind>
        </topic_rule>
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
GOV

for doc in governance permissions; do
  openssl smime -sign -in "$OUT/$doc.xml" -text -out "$OUT/$doc.p7s" -signer "$ca_cert" \
    -inkey "$ca_key" 2>/dev/null
done
set +f
chmod 0644 "$ca_cert" "$OUT"/*.xml "$OUT"/*.p7s "$OUT"/identities/*.cert.pem
echo "DDS Security files for $(identities | wc -l) identities in $OUT (domains $DMIN-$DMAX)"
