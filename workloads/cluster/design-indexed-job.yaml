# A Kubernetes Indexed Job running workloads/cluster/design.toml in 16
# shards of its variants: each pod is shard JOB_COMPLETION_INDEX of
# --shards (keep it equal to `completions`). The pods share one
# ReadWriteMany volume for the output; a retried pod keeps the segments it
# completed. When the Job is complete, merge:
#   kubectl apply -f workloads/cluster/design-indexed-job.yaml
#   kubectl wait --for=condition=complete job/pardyn-design --timeout=24h
#   then run `pardyn design workloads/cluster/design.toml --merge --out
#   /results/cluster-design` in a pod with the volume.
# The image must hold the pardyn command and this project's workloads/ in
# /opt/pardyn (e.g. `cargo install --path .` in a Dockerfile).
apiVersion: batch/v1
kind: Job
metadata:
  name: pardyn-design
spec:
  completionMode: Indexed
  completions: 16
  parallelism: 16
  backoffLimit: 32
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: pardyn
          image: pardyn:0.1.0
          workingDir: /opt/pardyn
          command:
            - pardyn
            - design
            - workloads/cluster/design.toml
            - --shards
            - "16"
            - --out
            - /results/cluster-design
            - --quiet
          resources:
            requests:
              cpu: "2"
              memory: 256Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: pardyn-results
