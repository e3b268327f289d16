# kubectl apply -k deploy/k8s applies every manifest below in dependency order (kustomize
# puts the Namespace first, then the ConfigMap and Services, then the workloads).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
resources:
  - namespace.yaml
  - configmap.yaml
  - discovery.yaml
  - learner.yaml
  - actor.yaml
