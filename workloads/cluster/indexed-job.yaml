# A Kubernetes Indexed Job running workloads/cluster/sweep.toml in 4 shards:
# each pod is shard JOB_COMPLETION_INDEX of --shards (keep it equal to
# `completions`). The pods share one ReadWriteMany volume for the output;
# a pod that is retried resumes from its shard's manifest. When the Job is
# complete, merge (see README.md):
#   kubectl apply -f workloads/cluster/indexed-job.yaml
#   kubectl wait --for=condition=complete job/pardyn-sweep --timeout=24h
#   then run `pardyn merge /results/cluster-sweep` in a pod with the volume.
# The image must hold the pardyn command and this project's workloads/ in
# /opt/pardyn (e.g. `cargo install --path .` in a Dockerfile).
apiVersion: batch/v1
kind: Job
metadata:
  name: pardyn-sweep
spec:
  completionMode: Indexed
  completions: 4
  parallelism: 4
  backoffLimit: 8
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: pardyn
          image: pardyn:0.1.0
          workingDir: /opt/pardyn
          command:
            - pardyn
            - run
            - workloads/cluster/sweep.toml
            - --shards
            - "4"
            - --out
            - /results/cluster-sweep
            - --quiet
          resources:
            requests:
              cpu: "2"
              memory: 512Mi
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: pardyn-results
