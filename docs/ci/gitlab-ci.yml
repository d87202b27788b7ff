# Golden frames on GitLab CI: .gitlab-ci.yml
stages:
  - test

golden-frames:
  stage: test
  image: python:3.11-bookworm
  variables:
    PIP_CACHE_DIR: "$CI_PROJECT_DIR/.cache/pip"
  cache:
    key:
      files:
        - pyproject.toml
    paths:
      - .venv/
      - .cache/pip/
  rules:
    - if: $CI_PIPELINE_SOURCE == "merge_request_event"
    - if: $CI_COMMIT_BRANCH
  before_script:
    - apt-get update -qq
    - apt-get install -y -qq --no-install-recommends libosmesa6 libegl1 libegl-mesa0 libgl1-mesa-dri
    - test -x .venv/bin/python || python -m venv .venv
    - .venv/bin/python -m pip install -e '.[test]'
  script:
    - .venv/bin/python -m pytest --dodgeshade-report=golden-report --dodgeshade-results=golden-results --junitxml=junit.xml
  after_script:
    # The summary in the job log, and as a merge-request note when a token with the api scope
    # is set as the masked CI/CD variable GOLDEN_REPORT_TOKEN.
    - test -f golden-report/summary.md || exit 0
    - cat golden-report/summary.md
    - >
      if [ "$CI_JOB_STATUS" = "failed" ] && [ -n "$CI_MERGE_REQUEST_IID" ] && [ -n "$GOLDEN_REPORT_TOKEN" ]; then
      curl --silent --show-error --fail --request POST --header "PRIVATE-TOKEN: $GOLDEN_REPORT_TOKEN"
      --data-urlencode "body@golden-report/summary.md"
      "$CI_API_V4_URL/projects/$CI_PROJECT_ID/merge_requests/$CI_MERGE_REQUEST_IID/notes";
      fi
  artifacts:
    when: always
    expire_in: 2 weeks
    expose_as: golden report
    paths:
      - golden-report/
      # the failing checks' frames, to approve: dodgeshade golden approve golden-results
      - golden-results/
    reports:
      junit: junit.xml
