# Hot standbys: pod chorus-learner-standby-N learns task goalN from the same stream as
# chorus-learner-N (learner.yaml) at ownership strength 1, so the actor follows it only while
# the primary (strength 2) is gone, and the primary takes over again when it is back
# (docs/deployment.md). Plain profiles only; a secure standby mounts the same identities as
# learner.yaml (learner-goalN may publish task goalN's parameters from any pod).
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: chorus-learner-standby
  labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner-standby}
spec:
  serviceName: chorus-learner-standby
  replicas: 4
  podManagementPolicy: Parallel
  selector:
    matchLabels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner-standby}
  template:
    metadata:
      labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner-standby}
    spec:
      terminationGracePeriodSeconds: 30
      affinity:  # not on the node of the learners it stands by for
        podAntiAffinity:
          preferredDuringSchedulingIgnoredDuringExecution:
            - weight: 100
              podAffinityTerm:
                topologyKey: kubernetes.io/hostname
                labelSelector:
                  matchLabels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner}
      containers:
        - name: learner
          image: chorus:latest
          command: ["/bin/sh", "-c"]
          args:
            - exec chorus-learner --task "goal${HOSTNAME##*-}" --domain "$CHORUS_DOMAIN"
              --profiles "$CHORUS_PROFILES" --wait-timeout 600 --out "/var/lib/chorus/$HOSTNAME"
              --ownership-strength 1
          envFrom:
            - configMapRef: {name: chorus-config}
          volumeMounts:
            - {name: out, mountPath: /var/lib/chorus}
          resources:
            requests: {cpu: 250m, memory: 128Mi}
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
  name: chorus-learner-standby
  labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner-standby}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: learner-standby}
