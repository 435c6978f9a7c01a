#!/usr/bin/env bash
# make-pki.sh DIR: a test PKI for the press cell's DDS Security (Cyclone DDS 0.10.2, OpenSSL 3).
# Creates in DIR one identity CA and one permissions CA (EC P-256; Cyclone 0.10.2 takes only P-256
# and RSA-2048 identities), the signed governance DIR/governance.p7s, and per role a folder
# DIR/<role>/ with cert.pem, key.pem and permissions.p7s (signed with `smime -sign -text`, the only
# form Cyclone accepts). Programs then take `--security DIR/<role>`.
#
# Roles (topics are press_<Name>; every grant is scoped to the partitions of the press ids below,
# one partition per press id, which is where every reader and writer of a secured program is):
#   runtime   publishes DriveOutputs, PressState, RuntimeStatus, Alarm, CommandResult,
#             ProfileStatus; subscribes DriveInputs, PressCommand, ProfileUpload, RuntimeStatus
#             (the last to see another runtime with its press id)
#   plant     publishes DriveInputs, PlantTruth_v3; subscribes DriveOutputs, PlantControl
#   bridge    the HMI bridge: operator rights plus ProfileUpload (the HMI page uploads profiles;
#             which browser user may do what is the bridge's login, see hmi-bridge/README.md)
#   operator  publishes PressCommand; subscribes PressState, RuntimeStatus, Alarm, CommandResult,
#             ProfileStatus
#   engineer  as operator plus ProfileUpload and PlantControl; subscribes every press topic
#   viewer    subscribes PressState, RuntimeStatus, Alarm (state only)
#
# Environment:
#   PRESSES           press ids (partitions) of every role but operator (default
#                     "press-1 press-2 press-3 press-4"; a pattern such as press-* works too)
#   OPERATOR_PRESSES  the operator's press ids (default: press-1 only, so that the operator of
#                     press-1 cannot command press-2)
#   PKI_SUBJECT       subject prefix (default C=DE,O=PressCo; no spaces after the commas)
#   PKI_DAYS          validity of the certificates and permissions in days (default 3650)
# An existing DIR is refused unless it holds a PKI made by this script (then it is made anew).
set -euo pipefail

die() { echo "make-pki: $*" >&2; exit 2; }
[ $# -eq 1 ] && [ -n "$1" ] || die "usage: make-pki.sh DIR (make pki DIR=...)"
dir=$1
command -v openssl >/dev/null || die "openssl not found"
if [ -e "$dir" ] && [ -n "$(ls -A "$dir" 2>/dev/null)" ] && [ ! -f "$dir/.press-pki" ]; then
    die "$dir exists and is not a PKI made by make-pki.sh; choose another DIR"
fi
presses=${PRESSES:-press-1 press-2 press-3 press-4}
op_presses=${OPERATOR_PRESSES:-press-1}
subj=${PKI_SUBJECT:-C=DE,O=PressCo}
days=${PKI_DAYS:-3650}
case "$subj" in *", "*) die "PKI_SUBJECT '$subj': no spaces after the commas (Cyclone refuses them)";; esac
[[ "$days" =~ ^[0-9]+$ ]] && [ "$days" -ge 1 ] || die "PKI_DAYS '$days': a number of days >= 1"

rm -rf "$dir"
mkdir -p "$dir"
touch "$dir/.press-pki"
cd "$dir"
q() { "$@" >/dev/null 2>&1 || { echo "make-pki: failed: $*" >&2; "$@"; exit 1; }; }
slashes() { echo "/${1//,//}"; }

for ca in identity_ca permissions_ca; do
    q openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out ${ca}_key.pem
    q openssl req -x509 -new -key ${ca}_key.pem -sha256 -days "$days" \
        -subj "$(slashes "$subj,CN=press_$ca")" -out ${ca}.pem
done
chmod 600 identity_ca_key.pem permissions_ca_key.pem

not_before=$(date -u -d '-1 day' +%Y-%m-%dT%H:%M:%S)
not_after=$(date -u -d "+$days days" +%Y-%m-%dT%H:%M:%S)

rule() { # topic-expression data-protection
    cat <<R
        <topic_rule>
          <topic_expression>$1</topic_expression>
          <enable_discovery_protection>true</enable_discovery_protection>
          <enable_liveliness_protection>true</enable_liveliness_protection>
          <enable_read_access_control>true</enable_read_access_control>
          <enable_write_access_control>true</enable_write_access_control>
          <metadata_protection_kind>NONE</metadata_protection_kind>
          <data_protection_kind>$2</data_protection_kind>
        </topic_rule>
R
}
# Governance: join access control; discovery and liveliness encrypted; one protection layer per
# topic (the data: rtps and metadata protection would each add one more, 1.2-1.6x the round trip
# per layer): commands and uploads encrypted, the process data and state signed. The first rule
# that matches wins.
{
    cat <<G
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>0</min><max>230</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>NONE</rtps_protection_kind>
      <topic_access_rules>
G
    rule press_PressCommand_v2 ENCRYPT
    rule press_ProfileUpload ENCRYPT
    rule press_PlantControl ENCRYPT
    rule 'press_*' SIGN
    rule '*' NONE
    cat <<G
      </topic_access_rules>
    </domain_rule>
  </domain_access_rules>
</dds>
G
} >governance.xml
q openssl smime -sign -text -in governance.xml -out governance.p7s \
    -signer permissions_ca.pem -inkey permissions_ca_key.pem

topics() { for t in "$@"; do echo "<topic>press_$t</topic>"; done; }
parts() { for p in $1; do echo "<partition>$p</partition>"; done; }

# permissions ROLE PRESS-IDS "PUBLISHED" "SUBSCRIBED"
permissions() {
    local role=$1 ids=$2 pub=$3 sub=$4
    {
        cat <<P
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">
  <permissions>
    <grant name="${role}_grant">
      <subject_name>$subj,CN=$role</subject_name>
      <validity><not_before>$not_before</not_before><not_after>$not_after</not_after></validity>
      <allow_rule>
        <domains><id_range><min>0</min><max>230</max></id_range></domains>
P
        if [ -n "$pub" ]; then
            echo "        <publish><topics>$(topics $pub)</topics><partitions>$(parts "$ids")</partitions></publish>"
        fi
        echo "        <subscribe><topics>$(topics $sub)</topics><partitions>$(parts "$ids")</partitions></subscribe>"
        cat <<P
      </allow_rule>
      <default>DENY</default>
    </grant>
  </permissions>
</dds>
P
    } >"$role/permissions.xml"
    q openssl smime -sign -text -in "$role/permissions.xml" -out "$role/permissions.p7s" \
        -signer permissions_ca.pem -inkey permissions_ca_key.pem
}

identity() {
    local role=$1
    mkdir -p "$role"
    q openssl genpkey -algorithm EC -pkeyopt ec_paramgen_curve:P-256 -out "$role/key.pem"
    chmod 600 "$role/key.pem"
    q openssl req -new -key "$role/key.pem" -subj "$(slashes "$subj,CN=$role")" -out "$role/cert.csr"
    q openssl x509 -req -in "$role/cert.csr" -CA identity_ca.pem -CAkey identity_ca_key.pem \
        -CAcreateserial -sha256 -days "$days" -out "$role/cert.pem"
    rm -f "$role/cert.csr"
}

# Topic names of contract v3 (idl/README.md): a renamed topic must be renamed here too.
state="PressState_v2 RuntimeStatus Alarm Contract"
client_sub="$state CommandResult_v2 ProfileStatus ProfileList"
for r in runtime plant bridge operator engineer viewer; do identity $r; done
permissions runtime "$presses" \
    "DriveOutputs PressState_v2 RuntimeStatus Alarm CommandResult_v2 ProfileStatus ProfileList Contract" \
    "DriveInputs PressCommand_v2 ProfileUpload RuntimeStatus PlantTruth_v3"
permissions plant "$presses" "DriveInputs PlantTruth_v3" "DriveOutputs PlantControl"
permissions bridge "$presses" "PressCommand_v2 ProfileUpload" "$client_sub PlantTruth_v3"
permissions operator "$op_presses" "PressCommand_v2" "$client_sub"
permissions engineer "$presses" "PressCommand_v2 ProfileUpload PlantControl" \
    "$client_sub PlantTruth_v3 DriveOutputs DriveInputs PlantControl"
permissions viewer "$presses" "" "$state"
rm -f identity_ca.srl
echo "make-pki: $PWD: identity and permissions CAs, governance.p7s, roles runtime plant bridge" \
    "operator engineer viewer (presses: $presses; operator: $op_presses)"
