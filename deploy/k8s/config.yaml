# Settings every chorus pod reads (the Kubernetes twin of deploy/systemd/chorus.env).
apiVersion: v1
kind: ConfigMap
metadata:
  name: chorus-config
  labels: {app.kubernetes.io/name: chorus}
data:
  CHORUS_DOMAIN: "0"
  # UDP only.
  CHORUS_PROFILES: /usr/share/chorus/qos/chorus-udp.xml
  # Makes the SIMPLE participant of chorus-udp.xml a client of the discovery server.
  ROS_DISCOVERY_SERVER: chorus-discovery:11811
  # "true": every pod uses its role's secure profile from the chorus-identities Secret
  # (/etc/chorus/security/ROLE/profiles.xml, see secret.yaml) and no discovery server.
  CHORUS_SECURE: "false"
