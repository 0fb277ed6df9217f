# Identities for the secure variant. Do not fill this file in by hand: make them with
#   deploy/security/make-identities --out ids --files-at /etc/chorus/security --peers 10.96.0.50 actor \
#     learner-goal0:learner:goal0 learner-goal1:learner:goal1 learner-goal2:learner:goal2 learner-goal3:learner:goal3
# (learner pod N gets identity learner-goalN: it may publish task goalN's parameters only), and
# create the Secret from the files (keys as the pods' volume items expect):
#   args="--from-file=ca.pem=ids/ca.pem --from-file=governance.p7s=ids/governance.p7s"
#   for id in actor learner-goal0 learner-goal1 learner-goal2 learner-goal3; do
#     for f in cert.pem key.pem permissions.p7s profiles.xml; do args="$args --from-file=$id.$f=ids/$id/$f"; done
#   done
#   kubectl create secret generic chorus-identities $args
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
  learner-goal0.cert.pem: ""
  learner-goal0.key.pem: ""
  learner-goal0.permissions.p7s: ""
  learner-goal0.profiles.xml: ""
  learner-goal1.cert.pem: ""
  learner-goal1.key.pem: ""
  learner-goal1.permissions.p7s: ""
  learner-goal1.profiles.xml: ""
  learner-goal2.cert.pem: ""
  learner-goal2.key.pem: ""
  learner-goal2.permissions.p7s: ""
  learner-goal2.profiles.xml: ""
  learner-goal3.cert.pem: ""
  learner-goal3.key.pem: ""
  learner-goal3.permissions.p7s: ""
  learner-goal3.profiles.xml: ""
