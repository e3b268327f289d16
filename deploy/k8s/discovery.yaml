# The Fast DDS discovery server (DESIGN.md §8): learner and actors are its clients and find
# each other through it instead of multicast, which most CNIs do not carry. The Service gives
# it a stable name and ClusterIP: navrl resolves dds.discovery once at start, so clients keep
# reaching a restarted server pod. Data then flows pod to pod over UDP, not through here.
apiVersion: apps/v1
kind: Deployment
metadata:
  name: navrl-discovery
  namespace: navrl
  labels:
    app.kubernetes.io/name: navrl-discovery
    app.kubernetes.io/part-of: navrl
spec:
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: navrl-discovery
  template:
    metadata:
      labels:
        app.kubernetes.io/name: navrl-discovery
        app.kubernetes.io/part-of: navrl
    spec:
      terminationGracePeriodSeconds: 5
      securityContext:
        runAsNonRoot: true
        runAsUser: 1000
        runAsGroup: 1000
      containers:
        - name: discovery
          image: navrl:latest
          imagePullPolicy: IfNotPresent
          # The image's ENTRYPOINT is navrl; the server comes from Debian's fastdds-tools
          # (deploy/install-deps.sh). -i 0 is the server id navrl's clients expect; -b keeps
          # a backup file in the working directory, so a restarted container knows the
          # running processes again (without it they never register with it anew).
          command: ["fast-discovery-server", "-i", "0", "-l", "0.0.0.0", "-p", "11811", "-b"]
          workingDir: /var/lib/navrl-discovery
          ports:
            - name: discovery
              containerPort: 11811
              protocol: UDP
          resources:
            requests:
              cpu: 100m
              memory: 64Mi
            limits:
              cpu: 500m
              memory: 256Mi
          volumeMounts:
            - name: backup
              mountPath: /var/lib/navrl-discovery
      volumes:
        # Survives container restarts, not a new pod: see deploy/k8s/README.md.
        - name: backup
          emptyDir: {}
---
apiVersion: v1
kind: Service
metadata:
  name: navrl-discovery
  namespace: navrl
  labels:
    app.kubernetes.io/name: navrl-discovery
    app.kubernetes.io/part-of: navrl
spec:
  selector:
    app.kubernetes.io/name: navrl-discovery
  ports:
    - name: discovery
      protocol: UDP
      port: 11811
      targetPort: 11811
