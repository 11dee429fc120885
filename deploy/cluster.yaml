# Ray cluster launcher (`ray up deploy/cluster.yaml`) for a benchmark on AWS.
# Then: ray job submit --address http://<head>:8265 --working-dir . -- \
#         python -m pw_ray bench --config configs/bench/openai.yaml --out /home/ubuntu/runs/openai
cluster_name: pw-ray
max_workers: 8
provider:
  type: aws
  region: us-west-2
auth:
  ssh_user: ubuntu
available_node_types:
  head:
    node_config: {InstanceType: m6i.xlarge}
    resources: {CPU: 2}
  simulators:
    min_workers: 1
    max_workers: 8
    node_config: {InstanceType: c6i.4xlarge}   # 16 vCPUs: 16 simulator actors
    resources: {}
head_node_type: head
setup_commands:
  - sudo apt-get update -qq && sudo apt-get install -y -qq libegl1 libegl-mesa0 libgl1-mesa-dri libgl1
  - pip install -q "pw_ray @ git+https://example.invalid/your-org/pw_ray.git"   # or copy the wheel
  - echo 'export MUJOCO_GL=egl LP_NUM_THREADS=1 RAY_AUTH_MODE=token' >> ~/.bashrc
head_start_ray_commands:
  - ray stop
  - RAY_AUTH_MODE=token ray start --head --port=6379 --dashboard-host=0.0.0.0 --num-cpus=1
worker_start_ray_commands:
  - ray stop
  - RAY_AUTH_MODE=token ray start --address=$RAY_HEAD_IP:6379
