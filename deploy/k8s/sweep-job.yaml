# A sweep as a Kubernetes Indexed Job: pod k runs shard k of COSIM_SHARD_COUNT (cosim reads
# JOB_COMPLETION_INDEX, which Kubernetes sets, and COSIM_SHARD_COUNT, set below to the same
# number as completions). All pods write into one shared volume; cells are resumable, so a
# re-created Job redoes only unfinished cells. Afterwards: cosim report /results/paper.
#
#   kubectl apply -f deploy/k8s/sweep-job.yaml
#
# The image is one you build from this repository (make setup && cargo build --release, the
# checkout at /cosim); the volume claim is one your cluster provides.
apiVersion: batch/v1
kind: Job
metadata:
  name: cosim-sweep-paper
spec:
  completionMode: Indexed
  completions: 60
  parallelism: 60
  backoffLimit: 100
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: cosim
          image: cosim:latest
          workingDir: /cosim
          command: ["target/release/cosim", "sweep", "scenarios/paper.toml", "--out", "/results/paper", "--jobs", "2"]
          env:
            - name: COSIM_SHARD_COUNT
              value: "60"
          resources:
            requests: { cpu: "2", memory: 8Gi }
            limits: { cpu: "2", memory: 8Gi }
          volumeMounts:
            - { name: results, mountPath: /results }
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: cosim-results
