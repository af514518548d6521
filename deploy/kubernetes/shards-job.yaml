# An Indexed Job: pod i runs shard K = i + 1 of N (JOB_COMPLETION_INDEX counts from 0), writing into the
# shared volume. Keep `completions` and `parallelism` equal to N below. deploy/kubernetes/README.md.
apiVersion: batch/v1
kind: Job
metadata:
  name: dpbench-shards
spec:
  completionMode: Indexed
  completions: 8
  parallelism: 8
  backoffLimitPerIndex: 3
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: shard
          image: dpbench:latest
          env:
            - name: SCENARIO
              value: scenarios/robustness.toml
            - name: N
              value: "8"
            - name: OUTROOT
              value: /results/sweep
          command: ["/bin/sh", "-c"]
          args:
            - deploy/sweep.sh shard "$SCENARIO" "$((JOB_COMPLETION_INDEX + 1))" "$N" "$OUTROOT"
          resources:
            requests:
              cpu: "4"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: dpbench-results
