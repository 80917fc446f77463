# A vsasim sweep as a Kubernetes Indexed Job: `completions` pods, each running one shard
# (`vsasim sweep run` reads JOB_COMPLETION_INDEX and VSASIM_SHARD_COUNT), all writing into
# one ReadWriteMany volume. Plan first, into the volume (for example with a one-off pod, or
# `kubectl cp` a directory planned elsewhere: the plan holds absolute paths, so plan with
# the same paths the pods see, /opt/vsasim/... for the image below):
#
#   vsasim sweep plan /opt/vsasim/studies/groove_design.toml --out /sweeps/groove
#
# then `kubectl apply -f deploy/k8s/sweep-job.yaml`, and when the Job has completed run the
# report (the commented Job at the end, or `vsasim sweep report /sweeps/groove` anywhere the
# volume is mounted). A pod that is evicted loses only its running cases: the Job's retry
# (backoffLimitPerIndex) skips the finished ones. Keep VSASIM_SHARD_COUNT equal to
# `completions`.
apiVersion: batch/v1
kind: Job
metadata:
  name: vsasim-sweep-groove
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 2
  template:
    spec:
      restartPolicy: Never
      containers:
        - name: shard
          # An image with the vsasim binary and the repository's data at /opt/vsasim
          # (vehicles/, roads/, scenarios/, studies/); VSASIM_DATA_DIR points at it.
          image: registry.example.org/vsasim:latest
          command: ["vsasim", "sweep", "run", "/sweeps/groove", "--quiet", "--threads", "2"]
          env:
            - name: VSASIM_SHARD_COUNT
              value: "8"
            - name: VSASIM_DATA_DIR
              value: /opt/vsasim
          resources:
            requests: { cpu: "2", memory: 2Gi }
            limits: { cpu: "2", memory: 4Gi }
          volumeMounts:
            - { name: sweeps, mountPath: /sweeps }
      volumes:
        - name: sweeps
          persistentVolumeClaim:
            claimName: vsasim-sweeps   # ReadWriteMany (NFS, CephFS, EFS, Filestore)
# ---
# The report, after the Job above has completed:
# apiVersion: batch/v1
# kind: Job
# metadata: { name: vsasim-sweep-groove-report }
# spec:
#   template:
#     spec:
#       restartPolicy: Never
#       containers:
#         - name: report
#           image: registry.example.org/vsasim:latest
#           command: ["vsasim", "sweep", "report", "/sweeps/groove", "--require-complete"]
#           volumeMounts: [{ name: sweeps, mountPath: /sweeps }]
#       volumes: [{ name: sweeps, persistentVolumeClaim: { claimName: vsasim-sweeps } }]
