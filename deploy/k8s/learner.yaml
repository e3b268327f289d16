# The learner: one pod with a persistent volume for its run directory (metrics, plots,
# summary, checkpoints). A StatefulSet keeps the claim across pod restarts and reschedules;
# learner.sh (configmap.yaml) resumes from the checkpoint and idles once the run is done.
apiVersion: v1
kind: Service
metadata:
  name: navrl-learner
  namespace: navrl
  labels:
    app.kubernetes.io/name: navrl-learner
    app.kubernetes.io/part-of: navrl
spec:
  # Headless: gives the pod the stable name navrl-learner-0.navrl-learner. DDS does not use
  # it (the discovery server hands out pod addresses and ports), so no ports are listed.
  clusterIP: None
  selector:
    app.kubernetes.io/name: navrl-learner
---
apiVersion: apps/v1
kind: StatefulSet
metadata:
  name: navrl-learner
  namespace: navrl
  labels:
    app.kubernetes.io/name: navrl-learner
    app.kubernetes.io/part-of: navrl
spec:
  serviceName: navrl-learner
  replicas: 1
  selector:
    matchLabels:
      app.kubernetes.io/name: navrl-learner
  template:
    metadata:
      labels:
        app.kubernetes.io/name: navrl-learner
        app.kubernetes.io/part-of: navrl
    spec:
      # On SIGTERM navrl saves a checkpoint, the plot and summary.json before it exits.
      terminationGracePeriodSeconds: 120
      securityContext:
        runAsNonRoot: true
        runAsUser: 1000
        runAsGroup: 1000
        fsGroup: 1000          # the image's navrl user must be able to write the volume
      containers:
        - name: learner
          image: navrl:latest
          imagePullPolicy: IfNotPresent
          command: ["/bin/sh", "/etc/navrl/learner.sh"]
          env:
            - name: NAVRL_DISCOVERY
              value: navrl-discovery.navrl.svc:11811
            - name: NAVRL_RUN_DIR
              value: /runs/k8s
          resources:
            # PPO updates plus VAE fine-tuning on a depth reservoir (2048 frames: ~75 MB at
            # the fast preset's 128x72, ~1 GB at the thesis' 480x270).
            requests:
              cpu: "2"
              memory: 2Gi
            limits:
              cpu: "2"
              memory: 4Gi
          volumeMounts:
            - name: runs
              mountPath: /runs
            - name: config
              mountPath: /etc/navrl
              readOnly: true
      volumes:
        - name: config
          configMap:
            name: navrl-config
  volumeClaimTemplates:
    - metadata:
        name: runs
        labels:
          app.kubernetes.io/part-of: navrl
      spec:
        accessModes: ["ReadWriteOnce"]
        resources:
          requests:
            storage: 10Gi
