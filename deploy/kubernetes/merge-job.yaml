# The merge, applied after dpbench-shards completed:
#   kubectl wait --for=condition=complete job/dpbench-shards --timeout=24h && kubectl apply -f merge-job.yaml
apiVersion: batch/v1
kind: Job
metadata:
  name: dpbench-merge
spec:
  backoffLimit: 2
  template:
    spec:
      restartPolicy: OnFailure
      containers:
        - name: merge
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
            - deploy/sweep.sh merge "$SCENARIO" "$N" "$OUTROOT" "$OUTROOT/merged"
          volumeMounts:
            - name: results
              mountPath: /results
      volumes:
        - name: results
          persistentVolumeClaim:
            claimName: dpbench-results
