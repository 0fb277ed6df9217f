# One learner per task: pod chorus-learner-N learns task goalN (maze: replicas 4 = goal0..3).
# A StatefulSet keeps each task's name and output volume across restarts. Secure variant: pod N
# uses identity learner-goalN, which may publish only task goalN's parameters (secret.yaml).
# Ownership strength 2: the hot standbys of learner-standby.yaml (strength 1) act only while
# this task's pod is gone (docs/deployment.md).
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: chorus-learner
  labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner}
spec:
  serviceName: chorus-learner
  replicas: 4
  podManagementPolicy: Parallel
  selector:
    matchLabels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner}
  template:
    metadata:
      labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner}
    spec:
      terminationGracePeriodSeconds: 30
      containers:
        - name: learner
          image: chorus:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - if [ "$CHORUS_SECURE" = true ]; then
                CHORUS_PROFILES="/etc/chorus/security/learner-goal${HOSTNAME##*-}/profiles.xml"; unset ROS_DISCOVERY_SERVER;
              fi;
              exec chorus-learner --task "goal${HOSTNAME##*-}" --domain "$CHORUS_DOMAIN"
              --profiles "$CHORUS_PROFILES" --wait-timeout 600 --out "/var/lib/chorus/$HOSTNAME"
              --ownership-strength "${CHORUS_OWNERSHIP_STRENGTH:-2}"
          envFrom:
            - configMapRef: {name: chorus-config}
          volumeMounts:
            - {name: identities, mountPath: /etc/chorus/security, readOnly: true}
            - {name: out, mountPath: /var/lib/chorus}
          resources:
            requests: {cpu: 250m, memory: 128Mi}
      volumes:
        - name: identities
          secret:
            secretName: chorus-identities
            optional: true
            defaultMode: 0400
            items:
              - {key: ca.pem, path: ca.pem}
              - {key: governance.p7s, path: governance.p7s}
              - {key: learner-goal0.cert.pem, path: learner-goal0/cert.pem}
              - {key: learner-goal0.key.pem, path: learner-goal0/key.pem}
              - {key: learner-goal0.permissions.p7s, path: learner-goal0/permissions.p7s}
              - {key: learner-goal0.profiles.xml, path: learner-goal0/profiles.xml}
              - {key: learner-goal1.cert.pem, path: learner-goal1/cert.pem}
              - {key: learner-goal1.key.pem, path: learner-goal1/key.pem}
              - {key: learner-goal1.permissions.p7s, path: learner-goal1/permissions.p7s}
              - {key: learner-goal1.profiles.xml, path: learner-goal1/profiles.xml}
              - {key: learner-goal2.cert.pem, path: learner-goal2/cert.pem}
              - {key: learner-goal2.key.pem, path: learner-goal2/key.pem}
              - {key: learner-goal2.permissions.p7s, path: learner-goal2/permissions.p7s}
              - {key: learner-goal2.profiles.xml, path: learner-goal2/profiles.xml}
              - {key: learner-goal3.cert.pem, path: learner-goal3/cert.pem}
              - {key: learner-goal3.key.pem, path: learner-goal3/key.pem}
              - {key: learner-goal3.permissions.p7s, path: learner-goal3/permissions.p7s}
              - {key: learner-goal3.profiles.xml, path: learner-goal3/profiles.xml}
  volumeClaimTemplates:
    - metadata:
        name: out
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests: {storage: 1Gi}
---
apiVersion: v1
kind: Service
metadata:
  name: chorus-learner
  labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner}
