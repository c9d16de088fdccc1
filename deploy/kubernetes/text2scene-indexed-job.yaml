# text2scene batch as a Kubernetes Indexed Job: pod i runs shard i of JOBS.json (jobs k with
# k mod completions = i; the pod reads its index from JOB_COMPLETION_INDEX, which Kubernetes sets,
# and the shard count from T2S_SHARDS, which must equal .spec.completions). One GPU per pod;
# inputs and outputs on one ReadWriteMany volume that every pod mounts at /data.
#   kubectl apply -f deploy/kubernetes/text2scene-indexed-job.yaml
#   kubectl logs -f job/text2scene-batch       # or per index: -l batch.kubernetes.io/job-completion-index=3
#   kubectl run collect --rm -it --image=... -- text2scene batch /data/jobs.json --collect
# A failed pod (some job failed, exit 1) is retried per index up to backoffLimitPerIndex times
# (Kubernetes 1.29+); the retry skips the finished jobs and resumes the unfinished one.
apiVersion: v1
kind: PersistentVolumeClaim
metadata:
  name: text2scene-data
spec:
  accessModes: ["ReadWriteMany"]   # NFS, CephFS, EFS, Filestore ...: every pod reads and writes
  resources:
    requests:
      storage: 200Gi
---
apiVersion: batch/v1
kind: Job
metadata:
  name: text2scene-batch
spec:
  completionMode: Indexed
  completions: 8              # shards; keep T2S_SHARDS below equal to it
  parallelism: 4              # pods (GPUs) at once
  backoffLimitPerIndex: 3     # retries of one shard
  maxFailedIndexes: 8
  template:
    metadata:
      labels:
        app: text2scene
    spec:
      restartPolicy: Never    # required by backoffLimitPerIndex; a retry is a fresh pod
      containers:
        - name: text2scene
          image: registry.example.org/text2scene:latest   # docker build -f deploy/container/Dockerfile .
          args: ["text2scene", "batch", "/data/jobs.json", "--resume", "--clip", "/data/clip"]
          env:
            - name: T2S_SHARDS
              value: "8"
            - name: XDG_CACHE_HOME  # geometry caches: per pod, rebuilt when missing
              value: /cache
          resources:
            limits:
              nvidia.com/gpu: 1
              memory: 16Gi
            requests:
              cpu: "4"
              memory: 8Gi
          volumeMounts:
            - name: data
              mountPath: /data
            - name: cache
              mountPath: /cache
      volumes:
        - name: data
          persistentVolumeClaim:
            claimName: text2scene-data
        - name: cache
          emptyDir: {}
