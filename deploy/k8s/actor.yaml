# The actors: one core each, any number of replicas, added or removed at any time
# (kubectl scale deployment/navrl-actor --replicas=N). A new actor gets the current
# weights, level and command from the learner at once (TRANSIENT_LOCAL, DESIGN.md §8).
apiVersion: apps/v1
kind: Deployment
metadata:
  name: navrl-actor
  namespace: navrl
  labels:
    app.kubernetes.io/name: navrl-actor
    app.kubernetes.io/part-of: navrl
spec:
  replicas: 2
  selector:
    matchLabels:
      app.kubernetes.io/name: navrl-actor
  template:
    metadata:
      labels:
        app.kubernetes.io/name: navrl-actor
        app.kubernetes.io/part-of: navrl
    spec:
      terminationGracePeriodSeconds: 30
      securityContext:
        runAsNonRoot: true
        runAsUser: 1000
        runAsGroup: 1000
      containers:
        - name: actor
          image: navrl:latest
          imagePullPolicy: IfNotPresent
          # actor.sh (configmap.yaml) derives a unique --id from POD_IP.
          command: ["/bin/sh", "/etc/navrl/actor.sh"]
          env:
            - name: NAVRL_DISCOVERY
              value: navrl-discovery.navrl.svc:11811
            - name: POD_IP
              valueFrom:
                fieldRef:
                  fieldPath: status.podIP
          # requests == limits: Guaranteed QoS, so an actor gets its whole core (navrl runs
          # one libtorch thread per actor; --cpu pinning is not used in pods).
          resources:
            requests:
              cpu: "1"
              memory: 1Gi
            limits:
              cpu: "1"
              memory: 1Gi
          volumeMounts:
            - name: config
              mountPath: /etc/navrl
              readOnly: true
      volumes:
        - name: config
          configMap:
            name: navrl-config
