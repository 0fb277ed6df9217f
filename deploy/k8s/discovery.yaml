# Fast DDS discovery server: the rendezvous of every chorus pod (pod networks rarely carry
# multicast). Headless Service: the DNS name resolves to the pod's IP, and DDS talks to it
# directly.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: chorus-discovery
  labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: discovery}
spec:
  replicas: 1
  selector:
    matchLabels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: discovery}
  template:
    metadata:
      labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: discovery}
    spec:
      containers:
        - name: discovery
          image: chorus:0.1.0
          command: ["fastdds", "discovery", "-i", "0", "-l", "0.0.0.0", "-p", "11811"]
          ports:
            - {name: discovery, containerPort: 11811, protocol: UDP}
          resources:
            requests: {cpu: 50m, memory: 32Mi}
---
apiVersion: v1
kind: Service
metadata:
  name: chorus-discovery
  labels: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: discovery}
spec:
  clusterIP: None
  selector: {app.kubernetes.io/name: chorus, app.kubernetes.io/component: discovery}
  ports:
    - {name: discovery, port: 11811, targetPort: 11811, protocol: UDP}
