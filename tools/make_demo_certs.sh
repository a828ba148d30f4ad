#!/usr/bin/env bash
# Makes a DEMO DDS-Security set with openssl (never use it in production: the CA key sits next to
# the certificates). Usage: tools/make_demo_certs.sh <out_dir> [domain_range e.g. 0-232]
#
# <out_dir>/
#   ca.pem, ca.key               demo CA: identity CA and permissions CA (ECDSA P-256, SHA-256)
#   <name>.pem, <name>.key       participant certificates signed by the CA, for
#                                  publisher  - `ahrs run`: publishes every ahrs topic
#                                  echo       - subscribes to every ahrs topic
#                                  restricted - may subscribe to ahrs/status only
#   rogue_ca.pem, rogue.pem/.key a certificate from ANOTHER CA, with its own signed documents:
#                                it starts, but fails authentication with the others
#   governance.xml/.p7s          authentication + access control + encryption on every topic
#   permissions.xml/.p7s         the grants above, signed by the CA
#   <name>.yaml                  a config `dds:` section using that participant's files
set -euo pipefail
out=${1:?usage: make_demo_certs.sh <out_dir> [domain_min-domain_max]}
range=${2:-0-232}
dmin=${range%-*}
dmax=${range#*-}
mkdir -p "$out"
cd "$out"
org="ahrs demo"
days=3650

ec_key() { openssl ecparam -name prime256v1 -genkey -noout -out "$1" 2>/dev/null; }

# CA (self-signed).
ec_key ca.key
openssl req -x509 -new -key ca.key -sha256 -days $days -subj "/O=$org/CN=ahrs demo CA" \
  -out ca.pem 2>/dev/null

# Participant certificates.
cat > ext.cnf <<EXT
basicConstraints=CA:FALSE
keyUsage=digitalSignature,keyAgreement
EXT
issue() {  # name ca_pem ca_key
  ec_key "$1.key"
  openssl req -new -key "$1.key" -sha256 -subj "/O=$org/CN=$1" -out "$1.csr" 2>/dev/null
  openssl x509 -req -in "$1.csr" -CA "$2" -CAkey "$3" -CAcreateserial -sha256 -days $days \
    -extfile ext.cnf -out "$1.pem" 2>/dev/null
  rm -f "$1.csr"
}
for name in publisher echo restricted; do issue $name ca.pem ca.key; done

# A certificate from another CA: valid-looking, but not trusted by our participants.
ec_key rogue_ca.key
openssl req -x509 -new -key rogue_ca.key -sha256 -days $days -subj "/O=rogue/CN=rogue CA" \
  -out rogue_ca.pem 2>/dev/null
issue rogue rogue_ca.pem rogue_ca.key

cat > governance.xml <<GOV
<?xml version="1.0" encoding="UTF-8"?>
<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"
     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_governance.xsd">
  <domain_access_rules>
    <domain_rule>
      <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>
      <allow_unauthenticated_participants>false</allow_unauthenticated_participants>
      <enable_join_access_control>true</enable_join_access_control>
      <discovery_protection_kind>ENCRYPT</discovery_protection_kind>
      <liveliness_protection_kind>ENCRYPT</liveliness_protection_kind>
      <rtps_protection_kind>ENCRYPT</rtps_protection_kind>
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

grant() {  # name publish_topics subscribe_topics
  echo "    <grant name=\"$1\">"
  echo "      <subject_name>CN=$1,O=$org</subject_name>"
  echo "      <validity><not_before>2020-01-01T00:00:00</not_before><not_after>2040-01-01T00:00:00</not_after></validity>"
  for kind in publish subscribe; do
    local topics=$2
    [ $kind = subscribe ] && topics=$3
    [ -z "$topics" ] && continue
    echo "      <allow_rule>"
    echo "        <domains><id_range><min>$dmin</min><max>$dmax</max></id_range></domains>"
    echo "        <$kind><topics>"
    for t in $topics; do echo "          <topic>$t</topic>"; done
    echo "        </topics></$kind>"
    echo "      </allow_rule>"
  done
  echo "      <default>DENY</default>"
  echo "    </grant>"
}
all="ahrs/attitude ahrs/calibration ahrs/status rt/imu/data rt/imu/mag"
{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"'
  echo '     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">'
  echo '  <permissions>'
  grant publisher "$all" ""
  grant echo "" "$all"
  grant restricted "" "ahrs/status"
  echo '  </permissions>'
  echo '</dds>'
} > permissions.xml

# The rogue participant trusts its own CA and signs its own documents (it grants itself
# everything): locally consistent, so it starts, but our participants reject its identity.
{
  echo '<?xml version="1.0" encoding="UTF-8"?>'
  echo '<dds xmlns:xsi="http://www.w3.org/2001/XMLSchema-instance"'
  echo '     xsi:noNamespaceSchemaLocation="http://www.omg.org/spec/DDS-SECURITY/20170901/omg_shared_ca_permissions.xsd">'
  echo '  <permissions>'
  grant rogue "$all" "$all"
  echo '  </permissions>'
  echo '</dds>'
} > rogue_permissions.xml
cp governance.xml rogue_governance.xml

sign() { openssl smime -sign -in "$1.xml" -text -out "$1.p7s" -signer "$2.pem" -inkey "$2.key" 2>/dev/null; }
sign governance ca
sign permissions ca
sign rogue_governance rogue_ca
sign rogue_permissions rogue_ca

here=$(pwd)
for name in publisher echo restricted rogue; do
  ca=ca docs=""
  [ $name = rogue ] && ca=rogue_ca docs=rogue_
  cat > $name.yaml <<YAML
# DDS-Security demo config for participant '$name' (made by tools/make_demo_certs.sh)
dds:
  security:
    enabled: true
    identity_ca: $here/$ca.pem
    certificate: $here/$name.pem
    private_key: $here/$name.key
    permissions_ca: $here/$ca.pem
    governance: $here/${docs}governance.p7s
    permissions: $here/${docs}permissions.p7s
YAML
done
rm -f ext.cnf ./*.srl
echo "make_demo_certs: wrote a demo CA, certificates for publisher, echo, restricted, rogue and" \
  "signed governance/permissions to $here" >&2
