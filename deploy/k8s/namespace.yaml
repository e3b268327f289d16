# Optional: every navrl manifest names this namespace. Using another one means changing
# metadata.namespace in each file and the namespace in NAVRL_DISCOVERY (learner.yaml,
# actor.yaml), or: kubectl apply -n OTHER after removing the namespace lines.
apiVersion: v1
kind: Namespace
metadata:
  name: navrl
  labels:
    app.kubernetes.io/part-of: navrl
