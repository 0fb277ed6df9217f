# The behavior actor: one replica (a second actor would be a second stream).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: chorus-actor
  labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: actor}
spec:
  replicas: 1
  strategy: {type: Recreate}
  selector:
    matchLabels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: actor}
  template:
    metadata:
      labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: actor}
    spec:
      terminationGracePeriodSeconds: 30
      containers:
        - name: actor
          image: chorus:0.1.0
          command: ["/bin/sh", "-c"]
          args:
            - if [ "$CHORUS_SECURE" = true ]; then
                CHORUS_PROFILES=/etc/chorus/security/actor/profiles.xml; unset ROS_DISCOVERY_SERVER;
              fi;
              exec chorus-actor --domain "$CHORUS_DOMAIN" --profiles "$CHORUS_PROFILES"
              --behavior switching --steps 0 --wait-learners 1 --out /var/lib/chorus/actor
          envFrom:
            - configMapRef: {name: chorus-config}
          volumeMounts:
            - {name: identities, mountPath: /etc/chorus/security, readOnly: true}
            - {name: state, mountPath: /var/lib/chorus}
          resources:
            requests: {cpu: 500m, memory: 128Mi}
      volumes:
        - name: identities
          secret:
            secretName: chorus-identities
            optional: true
            defaultMode: 0400
            items:
              - {key: ca.pem, path: ca.pem}
              - {key: governance.p7s, path: governance.p7s}
              - {key: actor.cert.pem, path: actor/cert.pem}
              - {key: actor.key.pem, path: actor/key.pem}
              - {key: actor.permissions.p7s, path: actor/permissions.p7s}
              - {key: actor.profiles.xml, path: actor/profiles.xml}
        - name: state
          emptyDir: {}
---
# Secure variant only: a stable address for the initial-peer discovery of secure profiles
# (make-identities --peers 10.96.0.50); pick a free address of your service CIDR.
apiVersion: v1
kind: Service
metadata:
  name: chorus-actor
  labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: actor}
spec:
  clusterIP: 10.96.0.50
  selector: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: actor}
  ports:
    - {name: rtps-meta, port: 7410, targetPort: 7410, protocol: UDP}
