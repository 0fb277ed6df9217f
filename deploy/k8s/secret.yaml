# Identities for the secure variant. Do not fill this file in by hand: make them with
#   deploy/security/make-identities --out ids --files-at /etc/chorus/security --peers 10.96.0.50 actor learner
# and create the Secret from the files (keys as the pods' volume items expect):
#   kubectl create secret generic chorus-identities --from-file=ca.pem=ids/ca.pem \
#     --from-file=governance.p7s=ids/governance.p7s \
#     --from-file=actor.cert.pem=ids/actor/cert.pem --from-file=actor.key.pem=ids/actor/key.pem \
#     --from-file=actor.permissions.p7s=ids/actor/permissions.p7s --from-file=actor.profiles.xml=ids/actor/profiles.xml \
#     --from-file=learner.cert.pem=ids/learner/cert.pem --from-file=learner.key.pem=ids/learner/key.pem \
#     --from-file=learner.permissions.p7s=ids/learner/permissions.p7s \
#     --from-file=learner.profiles.xml=ids/learner/profiles.xml
# This manifest only declares the Secret's shape (the CA key ids/ca.key never goes in).
apiVersion: v1
kind: Secret
metadata:
  name: chorus-identities
  labels: {app.kubernetes.io/name: chorus}
type: Opaque
stringData:
  ca.pem: ""
  governance.p7s: ""
  actor.cert.pem: ""
  actor.key.pem: ""
  actor.permissions.p7s: ""
  actor.profiles.xml: ""
  learner.cert.pem: ""
  learner.key.pem: ""
  learner.permissions.p7s: ""
  learner.profiles.xml: ""
